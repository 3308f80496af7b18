#pragma once
/// \file session_dispatch.hpp
/// The Monte Carlo's session kernels (sim/session_kernels.hpp) of every instruction set of this
/// build and the run-time choice among them (isa_dispatch.hpp): src/isa/session_impl.hpp compiled
/// once per SIMD set of cmake/BalcalIsa.cmake (session_<isa>.cpp, generated from session.cpp.in,
/// with -ffp-contract=off), the scalar reference (sim/) for the set without SIMD. The batch solver
/// (batch_solver.hpp) is the other table; a Monte Carlo uses the two of one set.

#include <string_view>

#include "batch_solver.hpp"
#include "isa_dispatch.hpp"
#include "sim/session_kernels.hpp"

namespace balcal::app {

/// The session kernels of one instruction set: the scalar simulator's results, bit for bit.
struct SessionKernels {
  std::string_view name;  ///< the set's name in cmake/BalcalIsa.cmake (what --isa takes)
  /// The session simulation: the scalar simulator's means.
  SimulateMeansFn simulate_means = nullptr;
  /// The sweeps' statistics: ErrorAccumulator's.
  AccumulateSweepsFn accumulate_sweeps = nullptr;
};

/// The session kernels of every set this build has and the run-time choice among them.
[[nodiscard]] const IsaDispatch<SessionKernels>& session_kernel_sets() noexcept;

/// The session kernels of `solver`'s instruction set; of the widest set for nullptr.
[[nodiscard]] inline const SessionKernels& session_kernels_of(const BatchSolver* solver) noexcept {
  const SessionKernels* k = solver != nullptr ? session_kernel_sets().find(solver->name) : nullptr;
  return k != nullptr ? *k : session_kernel_sets().widest();
}

}  // namespace balcal::app
