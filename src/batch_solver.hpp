#pragma once
/// \file batch_solver.hpp
/// The app's batch solver, chosen at run time: include/balcal/batch.hpp compiled once per
/// instruction set (src/batch_isa/solver_<isa>.cpp: scalar, sse2 = the x86-64 baseline, avx2 =
/// -march=x86-64-v3, avx512 = -march=x86-64-v4) and the widest one the CPU runs picked when the
/// program asks (cpu_features.hpp). One binary runs everywhere and uses what it finds; the
/// exported library target still gets no flag.
///
/// Results: every set gives the scalar path's statuses exactly and its angles within 1e-12° plus
/// the rounding of G = C·M, 8ε·|G|/hypot(gx, gy) rad (tests/test_batch_solver.cpp): ~1e-12° a
/// little off vertical, more where the toolface itself is that ill-conditioned (1.5e-5° between
/// sets at I ≈ 6e-11°). The last bits differ between sets (FMA, vector width); the "sse2" set's
/// kernels give the same bits on every x86-64 CPU (docs/batch.md, "Run-time choice").
///
/// One-definition rule: an inline function outside batch.hpp's per-ISA namespace that a kernel
/// calls out of line is emitted by every per-ISA object, compiled with that object's flags, and
/// the linker keeps one copy for the whole program. batch_solver.cpp (baseline flags) emits each
/// of them itself and is linked before the per-ISA objects, so the kept copy is a baseline one;
/// the test batch_solver_symbols checks, with nm, that it emits all of them.

#include <cstddef>
#include <span>
#include <string_view>

#include "balcal/batch.hpp"
#include "balcal/correction.hpp"
#include "session_kernels.hpp"

namespace balcal::app {

/// The kernels of one instruction set. Every function is a balcal::solve_attitudes_deg()
/// overload of that set (no heap, no exceptions, no threads).
struct BatchSolver {
  template <class S>
  using SoaFn = BatchCounts (*)(const Correction<S>&, VectorColumns<S>, AttitudeColumns<S>);
  template <class S>
  using AosFn = BatchCounts (*)(const Correction<S>&, std::span<const Vector3<S>>,
                                AttitudeColumns<S>);

  std::string_view name;         ///< "avx512", "avx2", "sse2" or "scalar" (what --isa takes)
  std::string_view isa;          ///< balcal::batch_isa() of its translation unit, e.g. "avx512_fma"
  std::size_t width_double = 1;  ///< samples per vector
  std::size_t width_float = 1;
  SoaFn<double> soa_double = nullptr;
  SoaFn<float> soa_float = nullptr;
  AosFn<double> aos_double = nullptr;
  AosFn<float> aos_float = nullptr;
  /// The Monte Carlo's session simulation of this set (session_kernels.hpp): the scalar
  /// simulator's means, bit for bit.
  SimulateMeansFn simulate_means = nullptr;
  /// The Monte Carlo's sweep statistics of this set (session_kernels.hpp): ErrorAccumulator's,
  /// bit for bit.
  AccumulateSweepsFn accumulate_sweeps = nullptr;

  /// Corrects and solves m on one thread: out[i] = solve_attitude_deg(c.apply(m[i])).
  BatchCounts solve(const Correction<double>& c, VectorColumns<double> m,
                    AttitudeColumns<double> out) const noexcept {
    return soa_double(c, m, out);
  }
  BatchCounts solve(const Correction<float>& c, VectorColumns<float> m,
                    AttitudeColumns<float> out) const noexcept {
    return soa_float(c, m, out);
  }
  BatchCounts solve(const Correction<double>& c, std::span<const Vector3<double>> m,
                    AttitudeColumns<double> out) const noexcept {
    return aos_double(c, m, out);
  }
  BatchCounts solve(const Correction<float>& c, std::span<const Vector3<float>> m,
                    AttitudeColumns<float> out) const noexcept {
    return aos_float(c, m, out);
  }

  /// As solve(), split over opt.threads threads with balcal::parallel_chunks(): bit-identical
  /// to solve() for any thread count.
  template <class S>
  BatchCounts solve_parallel(const ParallelOptions& opt, const Correction<S>& c, VectorColumns<S> m,
                             AttitudeColumns<S> out) const {
    return parallel_chunks(m.size(), opt, [&](std::size_t begin, std::size_t end) {
      return solve(c, m.subrange(begin, end), out.subrange(begin, end));
    });
  }
};

/// The sets this CPU runs, widest first (the scalar fallback always last).
[[nodiscard]] std::span<const BatchSolver* const> available_batch_solvers() noexcept;

/// The widest set this CPU runs.
[[nodiscard]] const BatchSolver& widest_batch_solver() noexcept;

/// The set called `name` ("avx512", "avx2", "sse2", "scalar"), or the widest for "auto";
/// nullptr when the name is unknown or this CPU cannot run that set.
[[nodiscard]] const BatchSolver* find_batch_solver(std::string_view name) noexcept;

/// The names of every set this build has, runnable here or not, widest first.
[[nodiscard]] std::span<const std::string_view> built_batch_solver_names() noexcept;

namespace detail {
/// The per-ISA accessors (src/batch_isa/), for batch_solver.cpp's table only: a set the CPU
/// lacks may contain instructions it cannot run, and a call from elsewhere could also change
/// which archive member the linker loads first (the one-definition rule above).
const BatchSolver& batch_solver_scalar() noexcept;
const BatchSolver& batch_solver_sse2() noexcept;
const BatchSolver& batch_solver_avx2() noexcept;
const BatchSolver& batch_solver_avx512() noexcept;
}  // namespace detail

}  // namespace balcal::app
