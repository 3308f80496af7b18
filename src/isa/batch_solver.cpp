// Run-time choice of the batch solver (batch_solver.hpp). Compiled with the baseline flags, and
// linked before the per-set objects: it also emits the baseline copies of the inline functions
// outside batch.hpp's per-ISA namespace that the per-set kernels call out of line, so that the
// linker keeps these copies for the whole program (batch_solver.hpp, "One-definition rule"; the
// test batch_solver_symbols fails when one is missing here).
#include "batch_solver.hpp"

#include "balcal/attitude.hpp"
#include "balcal/batch.hpp"
#include "balcal/correction.hpp"

template balcal::AttitudeDeg<double> balcal::solve_attitude_deg<double>(
    const balcal::Vector3<double>&) noexcept;
template balcal::AttitudeDeg<float> balcal::solve_attitude_deg<float>(
    const balcal::Vector3<float>&) noexcept;
template balcal::AttitudeRad<double> balcal::detail::solve_attitude_unwrapped<double>(
    const balcal::Vector3<double>&) noexcept;
template balcal::AttitudeRad<float> balcal::detail::solve_attitude_unwrapped<float>(
    const balcal::Vector3<float>&) noexcept;
template class balcal::Correction<double>;
template class balcal::Correction<float>;

namespace balcal::detail {
namespace {
// BatchCounts::add is not a template: a kept pointer to it makes the including object emit it.
[[gnu::used]] void (BatchCounts::*const keep_batch_counts_add)(AttitudeStatus) noexcept =
    &BatchCounts::add;
}  // namespace
}  // namespace balcal::detail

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
