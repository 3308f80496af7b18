// Run-time choice of the batch solver (batch_solver.hpp). Compiled with the baseline flags.
#include "batch_solver.hpp"

#include "balcal/attitude.hpp"
#include "batch_baseline_copies.hpp"  // the baseline copies: see that file

namespace balcal::app {

// The per-set accessors (solver_<isa>.cpp, generated from solver.cpp.in), for this table only: a
// set the CPU lacks may contain instructions it cannot run, and a call from elsewhere could also
// change which archive member the linker loads first (the one-definition rule, batch_solver.hpp).
namespace detail {
#define BALCAL_ISA_DECLARE_(isa) const BatchSolver& batch_solver_##isa() noexcept;
BALCAL_ISA_SETS(BALCAL_ISA_DECLARE_)
#undef BALCAL_ISA_DECLARE_
}  // namespace detail

const IsaDispatch<BatchSolver>& batch_solvers() noexcept {
#define BALCAL_ISA_ENTRY_(isa) &detail::batch_solver_##isa(),
  static const IsaDispatch<BatchSolver> dispatch({BALCAL_ISA_SETS(BALCAL_ISA_ENTRY_)});
#undef BALCAL_ISA_ENTRY_
  return dispatch;
}

}  // namespace balcal::app
