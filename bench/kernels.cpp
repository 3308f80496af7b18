// Run-time choice of the batch kernels (kernels.hpp), compiled with the baseline flags.
#include "kernels.hpp"

#include <array>
#include <cstdlib>
#include <string_view>

#include "balcal/correction.hpp"
#include "batch_baseline_copies.hpp"  // the baseline copies: see that file
#include "cpu_features.hpp"

namespace balcal_bench {
namespace {

struct Table {
  std::array<const Kernels*, 4> list{};
  std::size_t count = 0;
};

const Table& table() {
  static const Table t = [] {
    Table r;
#if defined(BALCAL_BENCH_HAVE_AVX512)
    if (balcal::app::cpu_has_x86_64_v4()) r.list[r.count++] = &kernels_avx512();
#endif
#if defined(BALCAL_BENCH_HAVE_AVX2)
    if (balcal::app::cpu_has_x86_64_v3()) r.list[r.count++] = &kernels_avx2();
#endif
#if defined(BALCAL_BENCH_HAVE_SSE2)
    r.list[r.count++] = &kernels_sse2();
#endif
    r.list[r.count++] = &kernels_scalar();
    return r;
  }();
  return t;
}

}  // namespace

std::span<const Kernels* const> available_kernels() {
  const Table& t = table();
  return {t.list.data(), t.count};
}

const Kernels& best_kernels() {
  static const Kernels* best = [] {
    const auto list = available_kernels();
    if (const char* want = std::getenv("BALCAL_ISA")) {
      for (const Kernels* k : list) {
        if (std::string_view(k->name) == want) return k;
      }
    }
    return list.front();
  }();
  return *best;
}

}  // namespace balcal_bench
