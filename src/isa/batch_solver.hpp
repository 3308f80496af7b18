#pragma once
/// \file batch_solver.hpp
/// The app's batch solver, chosen at run time: include/balcal/batch.hpp compiled once per
/// instruction set of cmake/BalcalIsa.cmake (solver_<isa>.cpp, generated from solver.cpp.in:
/// avx512 = -march=x86-64-v4, avx2 = -march=x86-64-v3, sse2 = the x86-64 baseline, scalar) and
/// the widest one the CPU runs picked when the program asks (isa_dispatch.hpp). One binary runs
/// everywhere and uses what it finds; the exported library target still gets no flag.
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
#include "isa_dispatch.hpp"

namespace balcal::app {

/// The kernels of one instruction set. Every function is a balcal::solve_attitudes_deg()
/// overload of that set (no heap, no exceptions, no threads).
struct BatchSolver {
  template <class S>
  using SoaFn = BatchCounts (*)(const Correction<S>&, VectorColumns<S>, AttitudeColumns<S>);
  template <class S>
  using AosFn = BatchCounts (*)(const Correction<S>&, std::span<const Vector3<S>>,
                                AttitudeColumns<S>);
  template <class S>
  using GravityFn = BatchCounts (*)(VectorColumns<S>, AttitudeColumns<S>);

  std::string_view name;         ///< the set's name in cmake/BalcalIsa.cmake (what --isa takes)
  std::string_view isa;          ///< balcal::batch_isa() of its translation unit, e.g. "avx512_fma"
  std::size_t width_double = 1;  ///< samples per vector
  std::size_t width_float = 1;
  SoaFn<double> soa_double = nullptr;
  SoaFn<float> soa_float = nullptr;
  AosFn<double> aos_double = nullptr;
  AosFn<float> aos_float = nullptr;
  /// G given, no correction: bench_solve's "no correction" rows.
  GravityFn<double> gravity_double = nullptr;
  GravityFn<float> gravity_float = nullptr;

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
  /// Solves G itself on one thread: out[i] = solve_attitude_deg(g[i]).
  BatchCounts solve(VectorColumns<double> g, AttitudeColumns<double> out) const noexcept {
    return gravity_double(g, out);
  }
  BatchCounts solve(VectorColumns<float> g, AttitudeColumns<float> out) const noexcept {
    return gravity_float(g, out);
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

/// The batch solvers of every set this build has and the run-time choice among them (--isa:
/// find(), refusal()).
[[nodiscard]] const IsaDispatch<BatchSolver>& batch_solvers() noexcept;

/// The sets this CPU runs, widest first (the scalar fallback always last).
[[nodiscard]] inline std::span<const BatchSolver* const> available_batch_solvers() noexcept {
  return batch_solvers().available();
}

/// The widest set this CPU runs.
[[nodiscard]] inline const BatchSolver& widest_batch_solver() noexcept {
  return batch_solvers().widest();
}

/// The set called `name`, or the widest for "auto"; nullptr when the name is unknown or this CPU
/// cannot run that set.
[[nodiscard]] inline const BatchSolver* find_batch_solver(std::string_view name) noexcept {
  return batch_solvers().find(name);
}

}  // namespace balcal::app
