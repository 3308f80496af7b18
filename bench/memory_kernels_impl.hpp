// Included once per instruction set by memory_kernels_<isa>.cpp (generated from
// memory_kernels.cpp.in), which defines BALCAL_BENCH_KERNELS_FN (the accessor's name) and
// BALCAL_BENCH_KERNELS_NAME, and is compiled with that set's flags (cmake/BalcalIsa.cmake).
#include <cstdint>

#include "balcal/batch.hpp"
#include "memory_kernels.hpp"

namespace balcal_bench {

const MemoryKernels& BALCAL_BENCH_KERNELS_FN();

namespace {

// The memory-only kernels: the same bytes as the solve, almost no arithmetic (the compiler
// vectorizes these loops with the translation unit's instruction set).
template <class S>
void copy(const S* __restrict x, const S* __restrict y, const S* __restrict z, S* __restrict a,
          S* __restrict b, balcal::AttitudeStatus* __restrict st, std::size_t n) {
  if (st != nullptr) {
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = x[i] + y[i];
      b[i] = z[i];
      st[i] = balcal::AttitudeStatus::ok;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = x[i] + y[i];
      b[i] = z[i];
    }
  }
}

// As copy(), with streaming stores for the two outputs (the limit for a kernel that streams).
template <class S>
void copy_nt(const S* __restrict x, const S* __restrict y, const S* __restrict z, S* __restrict a,
             S* __restrict b, balcal::AttitudeStatus* __restrict st, std::size_t n) {
  namespace bd = balcal::batch_detail;
  constexpr std::size_t W = bd::width<S>;
  if constexpr (!bd::can_stream || W == 1) {
    copy(x, y, z, a, b, st, n);
  } else {
    const auto aligned = [](const S* q) {
      return reinterpret_cast<std::uintptr_t>(q) % (W * sizeof(S)) == 0;
    };
    std::size_t i = 0;
    for (; i < n && !aligned(a + i); ++i) {
      a[i] = x[i] + y[i];
      b[i] = z[i];
      if (st != nullptr) st[i] = balcal::AttitudeStatus::ok;
    }
    const bool b_aligned = aligned(b + i);
    for (; i + W <= n; i += W) {
      bd::store_stream(a + i, bd::load(x + i) + bd::load(y + i));
      if (b_aligned)
        bd::store_stream(b + i, bd::load(z + i));
      else
        bd::store(b + i, bd::load(z + i));
      if (st != nullptr) {
        for (std::size_t j = 0; j < W; ++j) st[i + j] = balcal::AttitudeStatus::ok;
      }
    }
    for (; i < n; ++i) {
      a[i] = x[i] + y[i];
      b[i] = z[i];
      if (st != nullptr) st[i] = balcal::AttitudeStatus::ok;
    }
    bd::stream_fence();
  }
}

template <class S>
void copy_aos(const S* __restrict xyz, S* __restrict a, S* __restrict b,
              balcal::AttitudeStatus* __restrict st, std::size_t n) {
  if (st != nullptr) {
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = xyz[3 * i] + xyz[3 * i + 1];
      b[i] = xyz[3 * i + 2];
      st[i] = balcal::AttitudeStatus::ok;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = xyz[3 * i] + xyz[3 * i + 1];
      b[i] = xyz[3 * i + 2];
    }
  }
}

// Constant-initialised: no code of this translation unit runs before the CPU check.
constexpr MemoryKernels kernels{
    .name = BALCAL_BENCH_KERNELS_NAME,
    .copy_d = &copy<double>,
    .copy_aos_d = &copy_aos<double>,
    .copy_f = &copy<float>,
    .copy_nt_d = &copy_nt<double>,
    .copy_nt_f = &copy_nt<float>,
    .copy_aos_f = &copy_aos<float>,
};

}  // namespace

const MemoryKernels& BALCAL_BENCH_KERNELS_FN() { return kernels; }

}  // namespace balcal_bench
