// Included once per instruction set by solver_<isa>.cpp (generated from solver.cpp.in), which
// defines BALCAL_APP_SOLVER_FN (the accessor's name) and BALCAL_APP_SOLVER_NAME and is compiled
// with that set's flags (cmake/BalcalIsa.cmake). Everything batch.hpp defines here lands in its
// per-ISA namespace.
#include "balcal/batch.hpp"
#include "batch_solver.hpp"

namespace balcal::app {

namespace detail {
const BatchSolver& BALCAL_APP_SOLVER_FN() noexcept;
}  // namespace detail

namespace {

template <class S>
BatchCounts soa(const Correction<S>& c, VectorColumns<S> m, AttitudeColumns<S> out) {
  return solve_attitudes_deg<S>(c, m, out);
}

template <class S>
BatchCounts gravity(VectorColumns<S> g, AttitudeColumns<S> out) {
  return solve_attitudes_deg<S>(g, out);
}

template <class S>
BatchCounts aos(const Correction<S>& c, std::span<const Vector3<S>> m, AttitudeColumns<S> out) {
  return solve_attitudes_deg<S>(c, m, out);
}

// Constant-initialised: no code of this translation unit runs before the CPU check.
constexpr BatchSolver solver{
    .name = BALCAL_APP_SOLVER_NAME,
    .isa = batch_isa(),
    .width_double = batch_simd_width<double>(),
    .width_float = batch_simd_width<float>(),
    .soa_double = &soa<double>,
    .soa_float = &soa<float>,
    .aos_double = &aos<double>,
    .aos_float = &aos<float>,
    .gravity_double = &gravity<double>,
    .gravity_float = &gravity<float>,
};

}  // namespace

const BatchSolver& detail::BALCAL_APP_SOLVER_FN() noexcept { return solver; }

}  // namespace balcal::app
