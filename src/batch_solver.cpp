// Run-time choice of the batch solver (batch_solver.hpp). Compiled with the baseline flags.
#include "batch_solver.hpp"

#include <array>

#include "balcal/attitude.hpp"
#include "batch_baseline_copies.hpp"  // the baseline copies: see that file
#include "cpu_features.hpp"

namespace balcal::app {
namespace {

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
