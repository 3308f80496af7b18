#pragma once
/// \file batch.hpp
/// Batch attitude solver: I and T (degrees) and a status for N samples at once, optionally through
/// a Correction (mean, least-squares or sector rule), with the semantics of solve_attitude_deg()
/// for every sample (docs/batch.md).
///
/// - Inputs: structure of arrays (VectorColumns: three spans) or an array of Vector3.
/// - Outputs: AttitudeColumns, three spans (inclination, toolface, status); an empty span is not
///   written, so outputs that are not asked for cost nothing.
/// - No heap allocation, no exceptions, no global state. The parallel front end
///   solve_attitudes_deg_parallel() starts std::threads, and only that one does.
/// - SIMD through xsimd when <xsimd/xsimd.hpp> is found (BALCAL_BATCH_SIMD=0 forces the scalar
///   fallback), for the widest instruction set the compiler flags enable (-mavx2 -mfma,
///   -mavx512f -mavx512dq, ...). This header never sets target flags: the baseline x86-64 build
///   uses SSE2. The functions live in an inline namespace named after that instruction set, so
///   translation units built with different flags can be linked into one program (run-time
///   dispatch: docs/batch.md, "Run-time choice") without breaking the one-definition rule.
///
/// Accuracy against solve_attitude_deg() (measured by tests/test_batch.cpp):
/// - atan2 is branch-free: an octant reduction to |t| ≤ tan(π/8) before the division, then a
///   minimax polynomial (relative error 3.5e-17 in double, 2.1e-8 in float before rounding); in
///   double the angles agree with std::atan2 within 1e-12° (measured ≤ 2.8e-14°).
/// - With a correction, G = C·M is evaluated with fused multiply-adds where the ISA has them, so
///   G may differ from Eigen's product by a rounding; the toolface then differs by up to about
///   4ε·|G|/hypot(gx, gy) rad (ε = machine epsilon), which matters near vertical only.
/// - Float: toolface error grows as about 3.5e-6°/I(deg) close to vertical (rounding of C·m in
///   float, not of this solver); use double below a few degrees of inclination.
/// - Statuses are always those of the scalar path: samples that are not finite, zero, tiny or
///   huge, within a factor 2 of the toolface threshold, or (sector rule) close to a sector edge
///   are solved by the scalar code itself. The blend rule needs no edge test (its G is
///   continuous); on sectors other than the quadrants from 0° it runs on the scalar code.

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <thread>
#include <type_traits>

#include "balcal/attitude.hpp"
#include "balcal/correction.hpp"
#include "balcal/design.hpp"
#include "balcal/types.hpp"

#ifndef BALCAL_BATCH_SIMD
#if defined(__has_include)
#if __has_include(<xsimd/xsimd.hpp>) && (defined(__SSE2__) || defined(__aarch64__))
#define BALCAL_BATCH_SIMD 1
#endif
#endif
#endif
#ifndef BALCAL_BATCH_SIMD
#define BALCAL_BATCH_SIMD 0
#endif

#if BALCAL_BATCH_SIMD
#include <xsimd/xsimd.hpp>
#if defined(__SSE2__)
#include <immintrin.h>
#define BALCAL_DETAIL_BATCH_CAN_STREAM true
#else
#define BALCAL_DETAIL_BATCH_CAN_STREAM false
#endif
#endif

// The inline namespace that holds the batch kernels: one per instruction set (and FMA or not).
#if !BALCAL_BATCH_SIMD
#define BALCAL_DETAIL_BATCH_ISA scalar
#elif defined(__AVX512F__)
#define BALCAL_DETAIL_BATCH_ISA avx512
#elif defined(__AVX2__)
#define BALCAL_DETAIL_BATCH_ISA avx2
#elif defined(__AVX__)
#define BALCAL_DETAIL_BATCH_ISA avx
#elif defined(__SSE4_1__)
#define BALCAL_DETAIL_BATCH_ISA sse4
#elif defined(__SSE2__)
#define BALCAL_DETAIL_BATCH_ISA sse2
#else
#define BALCAL_DETAIL_BATCH_ISA neon
#endif
#if defined(__FMA__) || defined(__aarch64__)
#define BALCAL_DETAIL_BATCH_FMA fma
#else
#define BALCAL_DETAIL_BATCH_FMA nofma
#endif
#define BALCAL_DETAIL_BATCH_CAT3(a, b, c) a##_##b##_##c
#define BALCAL_DETAIL_BATCH_NS_(a, b, c) BALCAL_DETAIL_BATCH_CAT3(a, b, c)
#define BALCAL_DETAIL_BATCH_NS \
  BALCAL_DETAIL_BATCH_NS_(batch_v1, BALCAL_DETAIL_BATCH_ISA, BALCAL_DETAIL_BATCH_FMA)
#if defined(__GNUC__) || defined(__clang__)
#define BALCAL_DETAIL_BATCH_INLINE [[gnu::always_inline]] inline
#define BALCAL_DETAIL_BATCH_COLD [[gnu::noinline, gnu::cold]]
#elif defined(_MSC_VER)
#define BALCAL_DETAIL_BATCH_INLINE __forceinline
#define BALCAL_DETAIL_BATCH_COLD __declspec(noinline)
#else
#define BALCAL_DETAIL_BATCH_INLINE inline
#define BALCAL_DETAIL_BATCH_COLD
#endif
#define BALCAL_DETAIL_BATCH_STR_(x) #x
#define BALCAL_DETAIL_BATCH_STR(x) BALCAL_DETAIL_BATCH_STR_(x)

// GCC 12 reports its own AVX-512 intrinsics (_mm512_undefined_pd() in _mm512_max_pd, ...) as
// "used uninitialized" once inlined here; silence that false positive for this header only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace balcal {

/// Structure-of-arrays input: the x, y and z components of N vectors, each span of size N.
template <class Scalar>
struct VectorColumns {
  std::span<const Scalar> x;
  std::span<const Scalar> y;
  std::span<const Scalar> z;

  [[nodiscard]] std::size_t size() const noexcept { return x.size(); }
  /// Samples [begin, end). Precondition: begin ≤ end ≤ size().
  [[nodiscard]] VectorColumns subrange(std::size_t begin, std::size_t end) const noexcept {
    return {x.subspan(begin, end - begin), y.subspan(begin, end - begin),
            z.subspan(begin, end - begin)};
  }
};

/// The three columns of an N×3 column-major Eigen matrix or Map (no copy; the matrix must outlive
/// the result).
template <class Derived>
[[nodiscard]] VectorColumns<typename Derived::Scalar> columns_of(
    const Eigen::PlainObjectBase<Derived>& m) noexcept {
  static_assert(Derived::ColsAtCompileTime == 3, "columns_of: the matrix must have 3 columns");
  static_assert(!Derived::IsRowMajor, "columns_of: the matrix must be column-major");
  const auto n = static_cast<std::size_t>(m.rows());
  return {{m.col(0).data(), n}, {m.col(1).data(), n}, {m.col(2).data(), n}};
}

/// As columns_of() for an Eigen::Map of an N×3 column-major matrix with unit inner stride.
template <class Scalar, int Options, class Stride>
[[nodiscard]] VectorColumns<Scalar> columns_of(
    const Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, 3>, Options, Stride>& m) noexcept {
  static_assert(Stride::InnerStrideAtCompileTime == 1 || Stride::InnerStrideAtCompileTime == 0,
                "columns_of: unit inner stride required");
  const auto n = static_cast<std::size_t>(m.rows());
  return {{m.col(0).data(), n}, {m.col(1).data(), n}, {m.col(2).data(), n}};
}

/// Outputs of a batch solve. Each span has size N or is empty (then it is not written).
template <class Scalar>
struct AttitudeColumns {
  std::span<Scalar> inclination_deg;  ///< I in [0°, 180°]; NaN for non-finite input
  std::span<Scalar> toolface_deg;     ///< T in [0°, 360°); 0 when undefined, NaN when non-finite
  std::span<AttitudeStatus> status;   ///< as solve_attitude_deg()

  /// Samples [begin, end) of the non-empty spans.
  [[nodiscard]] AttitudeColumns subrange(std::size_t begin, std::size_t end) const noexcept {
    const auto sub = [begin, end](auto s) { return s.empty() ? s : s.subspan(begin, end - begin); };
    return {sub(inclination_deg), sub(toolface_deg), sub(status)};
  }
};

/// How many samples of a batch ended in each status (always counted, even when the status span
/// is empty).
struct BatchCounts {
  std::size_t ok = 0;
  std::size_t toolface_undefined = 0;
  std::size_t zero_vector = 0;
  std::size_t non_finite_input = 0;

  [[nodiscard]] std::size_t total() const noexcept {
    return ok + toolface_undefined + zero_vector + non_finite_input;
  }
  BatchCounts& operator+=(const BatchCounts& o) noexcept {
    ok += o.ok;
    toolface_undefined += o.toolface_undefined;
    zero_vector += o.zero_vector;
    non_finite_input += o.non_finite_input;
    return *this;
  }
  void add(AttitudeStatus s) noexcept {
    switch (s) {
      case AttitudeStatus::ok: ++ok; break;
      case AttitudeStatus::toolface_undefined: ++toolface_undefined; break;
      case AttitudeStatus::zero_vector: ++zero_vector; break;
      case AttitudeStatus::non_finite_input: ++non_finite_input; break;
    }
  }
  friend bool operator==(const BatchCounts&, const BatchCounts&) = default;
};

/// Most threads the parallel front end starts.
inline constexpr unsigned max_batch_threads = 64;

/// How the parallel front end splits a batch.
struct ParallelOptions {
  unsigned threads = 1;  ///< threads to use, the calling one included (clamped to [1, 64])
  /// A batch is split only so far that every thread gets at least this many samples: below about
  /// 2·10⁴ samples in all, starting a thread costs more than it saves (docs/batch.md).
  std::size_t min_samples_per_thread = 10000;
};

/// Runs f(begin, end) -> BatchCounts over contiguous chunks of [0, n) on up to opt.threads
/// threads (the calling thread takes the first chunk) and sums the counts. Chunk starts are
/// multiples of 64. When a thread cannot be started its chunk runs on the calling thread.
/// Starts std::threads (which allocate); f must not throw.
template <class F>
BatchCounts parallel_chunks(std::size_t n, const ParallelOptions& opt, F&& f);

inline namespace BALCAL_DETAIL_BATCH_NS {

/// Name of the instruction set the batch kernels of this translation unit were compiled for
/// ("avx512_fma", "avx2_fma", "sse2_nofma", "scalar_nofma", ...).
[[nodiscard]] constexpr const char* batch_isa() noexcept {
  return BALCAL_DETAIL_BATCH_STR(BALCAL_DETAIL_BATCH_ISA) "_" BALCAL_DETAIL_BATCH_STR(
      BALCAL_DETAIL_BATCH_FMA);
}

/// Samples per SIMD vector in this translation unit (1 for the scalar fallback).
template <class Scalar>
[[nodiscard]] constexpr std::size_t batch_simd_width() noexcept;

/// Solves I and T (degrees) and the status of every sample G: out[i] = solve_attitude_deg(G[i]).
/// Preconditions (asserted): the three input spans have one size N; each output span has size N
/// or is empty. No heap, no exceptions.
template <class Scalar>
BatchCounts solve_attitudes_deg(VectorColumns<Scalar> g, AttitudeColumns<Scalar> out) noexcept;

/// As above for an array of vectors.
template <class Scalar>
BatchCounts solve_attitudes_deg(std::span<const Vector3<std::type_identity_t<Scalar>>> g,
                                AttitudeColumns<Scalar> out) noexcept;

/// Corrects and solves raw readings M: out[i] = solve_attitude_deg(c.apply(M[i])), with the
/// correction's rule (mean, least squares, sector or blend: each sample's sector chosen from
/// c.matrix()·M as Correction::sector_of() does; for EABC's quadrants from its signs).
template <class Scalar>
BatchCounts solve_attitudes_deg(const Correction<Scalar>& c, VectorColumns<Scalar> m,
                                AttitudeColumns<Scalar> out) noexcept;

/// As above for an array of raw readings.
template <class Scalar>
BatchCounts solve_attitudes_deg(const Correction<Scalar>& c,
                                std::span<const Vector3<std::type_identity_t<Scalar>>> m,
                                AttitudeColumns<Scalar> out) noexcept;

/// The four solves above, split over opt.threads threads for large batches. Results are
/// bit-identical to the single-threaded call for any thread count.
template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt, VectorColumns<Scalar> g,
                                         AttitudeColumns<Scalar> out);
template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt,
                                         std::span<const Vector3<std::type_identity_t<Scalar>>> g,
                                         AttitudeColumns<Scalar> out);
template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt, const Correction<Scalar>& c,
                                         VectorColumns<Scalar> m, AttitudeColumns<Scalar> out);
template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt, const Correction<Scalar>& c,
                                         std::span<const Vector3<std::type_identity_t<Scalar>>> m,
                                         AttitudeColumns<Scalar> out);

/// The batch path's atan(t) for t in [0, 1] (exposed for tests): the octant reduction (45° +
/// atan((t − 1)/(t + 1)) above tan(π/8)), its division, then t' + t'·s·P(s), s = t'², P a minimax
/// polynomial on |t'| ≤ tan(π/8) (10 coefficients in double, 4 in float).
template <class Scalar>
[[nodiscard]] Scalar batch_atan01(Scalar t) noexcept;

/// The batch path's atan2(y, x) in radians, (−π, π] (exposed for tests). Precondition:
/// (x, y) ≠ (0, 0), both finite.
template <class Scalar>
[[nodiscard]] Scalar batch_atan2(Scalar y, Scalar x) noexcept;

}  // namespace BALCAL_DETAIL_BATCH_NS

// ---------------------------------------------------------------------------------------------

template <class F>
BatchCounts parallel_chunks(std::size_t n, const ParallelOptions& opt, F&& f) {
  constexpr std::size_t granule = 64;
  std::size_t threads = std::clamp<unsigned>(opt.threads, 1u, max_batch_threads);
  const std::size_t per = std::max<std::size_t>(opt.min_samples_per_thread, 1);
  threads = std::min(threads, std::max<std::size_t>(n / per, 1));
  if (threads <= 1) return f(std::size_t(0), n);

  std::size_t chunk = (n + threads - 1) / threads;
  chunk = (chunk + granule - 1) / granule * granule;
  std::array<std::thread, max_batch_threads> pool;
  std::array<BatchCounts, max_batch_threads> counts{};
  for (std::size_t k = 1; k < threads; ++k) {
    const std::size_t begin = std::min(n, k * chunk);
    const std::size_t end = std::min(n, begin + chunk);
    if (begin >= end) break;
    try {
      pool[k] = std::thread([&f, &counts, k, begin, end] { counts[k] = f(begin, end); });
    } catch (...) {
      counts[k] = f(begin, end);
    }
  }
  counts[0] = f(std::size_t(0), std::min(n, chunk));
  BatchCounts total;
  for (std::size_t k = 0; k < threads; ++k) {
    if (pool[k].joinable()) pool[k].join();
    total += counts[k];
  }
  return total;
}

}  // namespace balcal

#include "balcal/detail/batch_kernel.hpp"

namespace balcal {
inline namespace BALCAL_DETAIL_BATCH_NS {

template <class Scalar>
constexpr std::size_t batch_simd_width() noexcept {
  return batch_detail::width<Scalar>;
}

template <class Scalar>
BatchCounts solve_attitudes_deg(VectorColumns<Scalar> g, AttitudeColumns<Scalar> out) noexcept {
  return batch_detail::run_soa<Scalar>(nullptr, g, out);
}

template <class Scalar>
BatchCounts solve_attitudes_deg(std::span<const Vector3<std::type_identity_t<Scalar>>> g,
                                AttitudeColumns<Scalar> out) noexcept {
  return batch_detail::run_aos<Scalar>(nullptr, g, out);
}

template <class Scalar>
BatchCounts solve_attitudes_deg(const Correction<Scalar>& c, VectorColumns<Scalar> m,
                                AttitudeColumns<Scalar> out) noexcept {
  return batch_detail::run_soa<Scalar>(&c, m, out);
}

template <class Scalar>
BatchCounts solve_attitudes_deg(const Correction<Scalar>& c,
                                std::span<const Vector3<std::type_identity_t<Scalar>>> m,
                                AttitudeColumns<Scalar> out) noexcept {
  return batch_detail::run_aos<Scalar>(&c, m, out);
}

template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt, VectorColumns<Scalar> g,
                                         AttitudeColumns<Scalar> out) {
  return parallel_chunks(g.size(), opt, [&](std::size_t b, std::size_t e) {
    return batch_detail::run_soa<Scalar>(nullptr, g.subrange(b, e), out.subrange(b, e));
  });
}

template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt,
                                         std::span<const Vector3<std::type_identity_t<Scalar>>> g,
                                         AttitudeColumns<Scalar> out) {
  return parallel_chunks(g.size(), opt, [&](std::size_t b, std::size_t e) {
    return batch_detail::run_aos<Scalar>(nullptr, g.subspan(b, e - b), out.subrange(b, e));
  });
}

template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt, const Correction<Scalar>& c,
                                         VectorColumns<Scalar> m, AttitudeColumns<Scalar> out) {
  return parallel_chunks(m.size(), opt, [&](std::size_t b, std::size_t e) {
    return batch_detail::run_soa<Scalar>(&c, m.subrange(b, e), out.subrange(b, e));
  });
}

template <class Scalar>
BatchCounts solve_attitudes_deg_parallel(const ParallelOptions& opt, const Correction<Scalar>& c,
                                         std::span<const Vector3<std::type_identity_t<Scalar>>> m,
                                         AttitudeColumns<Scalar> out) {
  return parallel_chunks(m.size(), opt, [&](std::size_t b, std::size_t e) {
    return batch_detail::run_aos<Scalar>(&c, m.subspan(b, e - b), out.subrange(b, e));
  });
}

template <class Scalar>
Scalar batch_atan01(Scalar t) noexcept {
  using V = batch_detail::Vec<Scalar>;
  alignas(64) std::array<Scalar, batch_detail::width<Scalar>> r;
  batch_detail::store(r.data(), batch_detail::atan01<Scalar>(V(t)));
  return r[0];
}

template <class Scalar>
Scalar batch_atan2(Scalar y, Scalar x) noexcept {
  // The vector code on a vector of copies: the same arithmetic as the batch path.
  using V = batch_detail::Vec<Scalar>;
  alignas(64) std::array<Scalar, batch_detail::width<Scalar>> r;
  batch_detail::store(r.data(), batch_detail::atan2v<Scalar>(V(y), V(x)));
  return r[0];
}

}  // namespace BALCAL_DETAIL_BATCH_NS
}  // namespace balcal

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
