// Run-time choice of the session kernels (session_dispatch.hpp). Compiled with the baseline
// flags.
#include "session_dispatch.hpp"

#include <array>

namespace balcal::app {

// The per-set kernels (session_<isa>.cpp, generated from session.cpp.in), for this table only (as
// the batch solvers', batch_solver.cpp).
namespace detail {
#define BALCAL_ISA_DECLARE_(isa)                                                                   \
  std::size_t simulate_means_##isa(const SessionModel& model, const SessionBlock& block) noexcept; \
  void accumulate_sweeps_##isa(const SweepBlock& block) noexcept;
#define BALCAL_ISA_NO_DECLARATION_(isa)
BALCAL_ISA_SETS_BY_KIND(BALCAL_ISA_DECLARE_, BALCAL_ISA_NO_DECLARATION_)
#undef BALCAL_ISA_DECLARE_
#undef BALCAL_ISA_NO_DECLARATION_
}  // namespace detail

namespace {

// A SIMD set's own kernels; the set without SIMD gets the scalar reference.
#define BALCAL_ISA_SIMD_ENTRY_(isa) \
  SessionKernels{#isa, &detail::simulate_means_##isa, &detail::accumulate_sweeps_##isa},
#define BALCAL_ISA_SCALAR_ENTRY_(isa) \
  SessionKernels{#isa, &detail::simulate_means_scalar_set, &detail::accumulate_sweeps_scalar_set},
constexpr SessionKernels sets[] = {
    BALCAL_ISA_SETS_BY_KIND(BALCAL_ISA_SIMD_ENTRY_, BALCAL_ISA_SCALAR_ENTRY_)};
#undef BALCAL_ISA_SIMD_ENTRY_
#undef BALCAL_ISA_SCALAR_ENTRY_
static_assert(std::size(sets) == built_isa_set_count);

}  // namespace

const IsaDispatch<SessionKernels>& session_kernel_sets() noexcept {
  static const IsaDispatch<SessionKernels> dispatch([] {
    std::array<const SessionKernels*, built_isa_set_count> table{};
    for (std::size_t i = 0; i < built_isa_set_count; ++i) table[i] = &sets[i];
    return table;
  }());
  return dispatch;
}

}  // namespace balcal::app
