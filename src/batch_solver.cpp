// Run-time choice of the batch solver (batch_solver.hpp). Compiled with the baseline flags.
#include "batch_solver.hpp"

#include <array>

#include "balcal/attitude.hpp"
#include "cpu_features.hpp"

// Baseline copies of the inline functions outside batch.hpp's per-ISA namespace that the per-ISA
// kernels call out of line (batch_solver.hpp): this object is linked before the per-ISA ones, so
// the linker keeps these. The test batch_solver_symbols fails when one is missing here.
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

namespace balcal::app {
namespace {

// BatchCounts::add is not a template: a kept pointer to it makes this object emit it.
[[gnu::used]] void (BatchCounts::*const keep_batch_counts_add)(AttitudeStatus) noexcept =
    &BatchCounts::add;

struct Table {
  std::array<const BatchSolver*, 4> list{};
  std::size_t count = 0;
};

const Table& table() noexcept {
  static const Table t = [] {
    Table r;
#if defined(BALCAL_APP_HAVE_AVX512)
    if (cpu_has_x86_64_v4()) r.list[r.count++] = &detail::batch_solver_avx512();
#endif
#if defined(BALCAL_APP_HAVE_AVX2)
    if (cpu_has_x86_64_v3()) r.list[r.count++] = &detail::batch_solver_avx2();
#endif
#if defined(BALCAL_APP_HAVE_BASELINE_SIMD)
    r.list[r.count++] = &detail::batch_solver_sse2();
#endif
    r.list[r.count++] = &detail::batch_solver_scalar();
    return r;
  }();
  return t;
}

}  // namespace

std::span<const BatchSolver* const> available_batch_solvers() noexcept {
  const Table& t = table();
  return {t.list.data(), t.count};
}

const BatchSolver& widest_batch_solver() noexcept { return *available_batch_solvers().front(); }

const BatchSolver* find_batch_solver(std::string_view name) noexcept {
  if (name == "auto") return &widest_batch_solver();
  for (const BatchSolver* s : available_batch_solvers()) {
    if (s->name == name) return s;
  }
  return nullptr;
}

std::span<const std::string_view> built_batch_solver_names() noexcept {
#if defined(BALCAL_APP_HAVE_AVX512)
  static constexpr std::array<std::string_view, 4> names{"avx512", "avx2", "sse2", "scalar"};
#elif defined(BALCAL_APP_HAVE_BASELINE_SIMD)
  static constexpr std::array<std::string_view, 2> names{"baseline", "scalar"};
#else
  static constexpr std::array<std::string_view, 1> names{"scalar"};
#endif
  return names;
}

}  // namespace balcal::app
