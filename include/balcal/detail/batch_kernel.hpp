#pragma once
/// \file detail/batch_kernel.hpp
/// The batch solver's kernel (internals of batch.hpp, which includes this header after its
/// configuration macros and declarations; not to be included on its own): the atan2 polynomial
/// and its octant reduction, the vector operations over xsimd or plain scalars, the fast-path
/// limits, the per-vector solve of every correction rule and the structure-of-arrays and
/// array-of-structures loops. docs/batch.md describes the design and its measurements.

#ifndef BALCAL_DETAIL_BATCH_NS
#error "balcal/detail/batch_kernel.hpp is part of balcal/batch.hpp: include that instead"
#endif

// The loops' memory tuning (docs/batch.md, "Large batches"; bench/README.md has the figures).
/// Software prefetch distance of the inputs, in samples (0: none), into L1.
#ifndef BALCAL_BATCH_PREFETCH
#define BALCAL_BATCH_PREFETCH 1024
#endif
/// The prefetch's locality hint (__builtin_prefetch): 3, into L1 (prefetcht0); the non-temporal
/// hint 0 (prefetchnta) was slower than no prefetch.
#define BALCAL_BATCH_PREFETCH_LOCALITY 3
/// Batches of at least this many samples (per thread) write I and T with streaming stores
/// (outputs beyond the caches: no read for ownership) where a vector is a whole cache line
/// (wants_stream()). Define as 0 to never stream.
#ifndef BALCAL_BATCH_STREAM_MIN_SAMPLES
#define BALCAL_BATCH_STREAM_MIN_SAMPLES (1u << 18)
#endif

namespace balcal {
inline namespace BALCAL_DETAIL_BATCH_NS {
namespace batch_detail {

// ---- coefficients -------------------------------------------------------------------------

/// Minimax coefficients of P in atan(t) = t + t·s·P(s), s = t², |t| ≤ tan(π/8) (the range after
/// the octant reduction, reduce_atan()), relative error of atan before rounding (Remez exchange,
/// scripts/atan-coefficients, docs/batch.md): 3.52e-17 in double (10 terms), 2.05e-8 in float
/// (4 terms).
template <class Scalar>
struct AtanPoly;

template <>
struct AtanPoly<double> {
  static constexpr std::array<long double, 10> c = {
      -0.3333333333333015082845822L,  0.199999999990889711899683L,
      -0.1428571419526244391794066L,  0.1111110665362876203281656L,
      -0.09090782413335130574909176L, 0.07690068311486242227792478L,
      -0.06641121274615369751388752L, 0.05692539361465802374004631L,
      -0.04359096142889458585937935L, 0.02125985324742371507982646L};
  /// s = t² + s_min in one FMA (t² is not rounded on its own, so it never underflows; without
  /// FMA it may, for |t| < 2⁻⁵¹¹: slower, same value): s stays normal, the polynomial never sees
  /// the subnormals, and t·Q(s) moves by s_min/3 relative (3e-31) at most. (One instruction, where
  /// max(t², s_min) took two: 3 % of the kernel with AVX-512.)
  static constexpr double s_min = 0x1p-100;
};

template <>
struct AtanPoly<float> {
  static constexpr std::array<long double, 4> c = {
      -0.3333294913862929413977636L, 0.1997771002599906411491548L, -0.1387767873992650914569362L,
      0.08053722710663772548417595L};
  /// s_min/3 = 3e-19 relative.
  static constexpr float s_min = 0x1p-60f;
};

/// The polynomial Q(s) = scale·(1 + s·P(s)) so that scale·atan(t) = t·Q(t²): one multiplication
/// at the end, and degrees (scale = 180/π) at no extra cost.
template <class S, std::size_t N>
constexpr std::array<S, N + 1> scaled_atan_poly(const std::array<long double, N>& c,
                                                long double scale) noexcept {
  std::array<S, N + 1> q{};
  q[0] = static_cast<S>(scale);
  for (std::size_t k = 0; k < N; ++k) q[k + 1] = static_cast<S>(c[k] * scale);
  return q;
}

template <class S>
struct AtanTables {
  static constexpr long double pi_l = 3.141592653589793238462643383279502884L;
  static constexpr auto rad = scaled_atan_poly<S>(AtanPoly<S>::c, 1.0L);
  static constexpr auto deg = scaled_atan_poly<S>(AtanPoly<S>::c, 180.0L / pi_l);
};

/// Figures of the fast path, per scalar.
template <class Scalar>
struct Limits {
  /// Fast path only when hypot(gx, gy) > 2·toolface_threshold·|G| (squared: 4·thr²): nearer the
  /// threshold the scalar path decides, so statuses equal solve_attitude_deg()'s exactly.
  static constexpr Scalar k_regular =
      Scalar(4) * toolface_threshold<Scalar>() * toolface_threshold<Scalar>();
  /// |G|² range of the fast path: no overflow, underflow or subnormal in its products.
  static constexpr Scalar n2_min =
      std::is_same_v<Scalar, double> ? Scalar(0x1p-600) : Scalar(0x1p-80f);
  static constexpr Scalar n2_max =
      std::is_same_v<Scalar, double> ? Scalar(0x1p+1000) : Scalar(0x1p+120f);
  /// Sector rule: a sample whose toolface (degrees) lies within
  /// sector_margin_abs + sector_margin_rel·|G|/hypot(gx, gy) of a sector edge is solved by the
  /// scalar path (covers the polynomial's error and a differently rounded C·M).
  static constexpr Scalar sector_margin_abs =
      std::is_same_v<Scalar, double> ? Scalar(1e-9) : Scalar(1e-3);
  static constexpr Scalar sector_margin_rel = Scalar(64) * std::numeric_limits<Scalar>::epsilon() *
                                              (Scalar(180) / std::numbers::pi_v<Scalar>);
};

// ---- vector operations: xsimd batches, or plain scalars for the fallback --------------------

#if BALCAL_BATCH_SIMD
template <class S>
using Vec = xsimd::batch<S>;
template <class S>
using Mask = xsimd::batch_bool<S>;
template <class S>
inline constexpr std::size_t width = Vec<S>::size;

template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> load(const S* p) noexcept {
  return Vec<S>::load_unaligned(p);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE void store(S* p, const Vec<S>& v) noexcept {
  v.store_unaligned(p);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> fmadd(const Vec<S>& a, const Vec<S>& b,
                                        const Vec<S>& c) noexcept {
  return xsimd::fma(a, b, c);
}
/// c − a·b (one FNMADD with FMA).
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> fnmadd(const Vec<S>& a, const Vec<S>& b,
                                         const Vec<S>& c) noexcept {
  return xsimd::fnma(a, b, c);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> vsel(const Mask<S>& m, const Vec<S>& a,
                                       const Vec<S>& b) noexcept {
  return xsimd::select(m, a, b);
}
/// Whether a mask is a vector of all-ones / all-zero lanes in the register type of the data
/// (SSE, AVX), so that it can be ANDed into a vector; AVX-512 masks are k registers, NEON's have
/// their own (integer) type.
#if defined(__SSE2__) && !defined(__AVX512F__)
inline constexpr bool vector_masks = true;
#else
inline constexpr bool vector_masks = false;
#endif
/// a where m is set, +0 elsewhere. With vector masks one AND: a blend costs 2–3 µops there (or
/// three instructions with SSE2). AVX-512 masks: a zero-masked move.
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> keep_where(const Mask<S>& m, const Vec<S>& a) noexcept {
  if constexpr (vector_masks) {
    return Vec<S>(static_cast<typename Mask<S>::register_type>(m)) & a;
  } else {
    return xsimd::select(m, a, Vec<S>(S(0)));
  }
}
/// +0 where m is set, a elsewhere (one AND-NOT with vector masks).
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> zero_where(const Mask<S>& m, const Vec<S>& a) noexcept {
  if constexpr (vector_masks) {
    // a AND NOT m (xsimd's bitwise_andnot(x, y) is ~x & y on some ISAs; spelled out instead).
    return a & ~Vec<S>(static_cast<typename Mask<S>::register_type>(m));
  } else {
    return xsimd::select(m, Vec<S>(S(0)), a);
  }
}
/// a + b where m is set, a elsewhere: a masked addition with AVX-512, a + (b AND m) otherwise.
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> add_where(const Mask<S>& m, const Vec<S>& a,
                                            const Vec<S>& b) noexcept {
  if constexpr (vector_masks) {
    return a + keep_where<S>(m, b);
  } else {
    return xsimd::select(m, a + b, a);
  }
}
/// a − b where m is set, a elsewhere.
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> sub_where(const Mask<S>& m, const Vec<S>& a,
                                            const Vec<S>& b) noexcept {
  if constexpr (vector_masks) {
    return a - keep_where<S>(m, b);
  } else {
    return xsimd::select(m, a - b, a);
  }
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Mask<S> mand(const Mask<S>& a, const Mask<S>& b) noexcept {
  return a && b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Mask<S> mor(const Mask<S>& a, const Mask<S>& b) noexcept {
  return a || b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE bool all_of(const Mask<S>& m) noexcept {
  return xsimd::all(m);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> vabs(const Vec<S>& v) noexcept {
  return xsimd::abs(v);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> vsqrt(const Vec<S>& v) noexcept {
  return xsimd::sqrt(v);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> vmin(const Vec<S>& a, const Vec<S>& b) noexcept {
  return xsimd::min(a, b);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> vmax(const Vec<S>& a, const Vec<S>& b) noexcept {
  return xsimd::max(a, b);
}
/// ⌊v⌋. Without a rounding instruction (SSE2 without SSE4.1, 32-bit NEON) xsimd computes it
/// through a conversion to integer, which is undefined for a NaN (UBSan's float-cast-overflow):
/// there a NaN lane is floored as 0. The kernel discards what a NaN lane computes from it (its
/// toolface and group; its status and angles come from the input), so the outputs are the same.
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> vfloor(const Vec<S>& v) noexcept {
#if defined(__SSE4_1__) || defined(__aarch64__)
  return xsimd::floor(v);
#else
  return xsimd::floor(vsel<S>(v == v, v, Vec<S>(S(0))));
#endif
}
/// a with the sign bit of s (a ≥ 0): bitwise OR of the sign, no mask XOR (broken for AVX-512
/// masks in Debian's xsimd 8.1.0).
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> or_sign(const Vec<S>& a, const Vec<S>& s) noexcept {
  return a | xsimd::bitofsign(s);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE void store_mask(bool* p, const Mask<S>& m) noexcept {
  m.store_unaligned(p);
}
/// Non-temporal (streaming) store of a full vector to a vector-aligned address: no read for
/// ownership, no cache pollution. Followed by stream_fence() before the data is handed over.
template <class S>
BALCAL_DETAIL_BATCH_INLINE void store_stream(S* p, const Vec<S>& v) noexcept {
#if defined(__AVX512F__)
  if constexpr (std::is_same_v<S, double>)
    _mm512_stream_pd(p, v);
  else
    _mm512_stream_ps(p, v);
#elif defined(__AVX__)
  if constexpr (std::is_same_v<S, double>)
    _mm256_stream_pd(p, v);
  else
    _mm256_stream_ps(p, v);
#elif defined(__SSE2__)
  if constexpr (std::is_same_v<S, double>)
    _mm_stream_pd(p, v);
  else
    _mm_stream_ps(p, v);
#else
  v.store_aligned(p);
#endif
}
BALCAL_DETAIL_BATCH_INLINE void stream_fence() noexcept {
#if defined(__SSE2__)
  _mm_sfence();
#endif
}
inline constexpr bool can_stream = BALCAL_DETAIL_BATCH_CAN_STREAM;

// Per-lane lookup of a quadrant's value, for the quadrant rules (EABC, EABC-blend). Coefficient k
// of the four quadrant matrices sits in one register, in "slot" order s = sx + 2·sy, sx and sy
// the sign bits of u_x and u_y: slot 0 is quadrant 0, 1 is 1, 2 is 3, 3 is 2. One lane permute
// per coefficient then gives each lane its own matrix, and a single product C_q·M replaces the
// four products and selections of the general path (docs/batch.md). The signs of ±0 may disagree
// with Correction::sector_of() (a zero is either sign there); such lanes lie on an edge, which the
// callers test.
#if defined(__AVX512F__)
inline constexpr bool lane_lookup = true;
using SlotIndex = __m512i;
/// The four quadrant values q[0..3] in slot order, repeated over the register.
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> slot_table(const std::array<S, 4>& q) noexcept {
  if constexpr (std::is_same_v<S, double>)
    return _mm512_setr_pd(q[0], q[1], q[3], q[2], q[0], q[1], q[3], q[2]);
  else
    return _mm512_setr_ps(q[0], q[1], q[3], q[2], q[0], q[1], q[3], q[2], q[0], q[1], q[3], q[2],
                          q[0], q[1], q[3], q[2]);
}
/// Each lane's slot (sx + 2·sy), as the permute's index.
template <class S>
BALCAL_DETAIL_BATCH_INLINE SlotIndex slot_of(const Vec<S>& ux, const Vec<S>& uy) noexcept {
  if constexpr (std::is_same_v<S, double>) {
    const __m512i x = _mm512_castpd_si512(ux);
    const __m512i y = _mm512_castpd_si512(uy);
    return _mm512_or_si512(_mm512_srli_epi64(x, 63),
                           _mm512_and_si512(_mm512_srli_epi64(y, 62), _mm512_set1_epi64(2)));
  } else {
    const __m512i x = _mm512_castps_si512(ux);
    const __m512i y = _mm512_castps_si512(uy);
    return _mm512_or_si512(_mm512_srli_epi32(x, 31),
                           _mm512_and_si512(_mm512_srli_epi32(y, 30), _mm512_set1_epi32(2)));
  }
}
/// The slot across the nearer edge: sy flipped where `near_x_axis`, else sx.
template <class S>
BALCAL_DETAIL_BATCH_INLINE SlotIndex neighbour_slot(const SlotIndex& s,
                                                    const Mask<S>& near_x_axis) noexcept {
  if constexpr (std::is_same_v<S, double>)
    return _mm512_mask_xor_epi64(_mm512_xor_si512(s, _mm512_set1_epi64(1)),
                                 static_cast<typename Mask<S>::register_type>(near_x_axis), s,
                                 _mm512_set1_epi64(2));
  else
    return _mm512_mask_xor_epi32(_mm512_xor_si512(s, _mm512_set1_epi32(1)),
                                 static_cast<typename Mask<S>::register_type>(near_x_axis), s,
                                 _mm512_set1_epi32(2));
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> lookup(const Vec<S>& table, const SlotIndex& s) noexcept {
  if constexpr (std::is_same_v<S, double>)
    return _mm512_permutexvar_pd(s, table);
  else
    return _mm512_permutexvar_ps(s, table);
}
#elif defined(__AVX2__)
inline constexpr bool lane_lookup = true;
/// 32-bit permute indices; a double's slot s is the index pair (2s, 2s + 1).
using SlotIndex = __m256i;
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> slot_table(const std::array<S, 4>& q) noexcept {
  if constexpr (std::is_same_v<S, double>)
    return _mm256_setr_pd(q[0], q[1], q[3], q[2]);
  else
    return _mm256_setr_ps(q[0], q[1], q[3], q[2], q[0], q[1], q[3], q[2]);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE SlotIndex slot_of(const Vec<S>& ux, const Vec<S>& uy) noexcept {
  // Two blends on the sign bits (a blend selects by a lane's sign bit): the index of slot sx,
  // then that index with sy's bit set where u_y is negative. Fewer instructions than shifting
  // the sign bits into an index.
  if constexpr (std::is_same_v<S, double>) {
    const __m256d low =
        _mm256_blendv_pd(_mm256_castsi256_pd(_mm256_set1_epi64x(0x0000000100000000)),
                         _mm256_castsi256_pd(_mm256_set1_epi64x(0x0000000300000002)), ux);
    const __m256d high = _mm256_or_pd(low, _mm256_castsi256_pd(_mm256_set1_epi32(4)));
    return _mm256_castpd_si256(_mm256_blendv_pd(low, high, uy));
  } else {
    const __m256 low = _mm256_blendv_ps(_mm256_castsi256_ps(_mm256_set1_epi32(0)),
                                        _mm256_castsi256_ps(_mm256_set1_epi32(1)), ux);
    const __m256 high = _mm256_or_ps(low, _mm256_castsi256_ps(_mm256_set1_epi32(2)));
    return _mm256_castps_si256(_mm256_blendv_ps(low, high, uy));
  }
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE SlotIndex neighbour_slot(const SlotIndex& s,
                                                    const Mask<S>& near_x_axis) noexcept {
  // XOR with 1 (sx) or 2 (sy); doubles: with 2 or 4 in both halves of the pair.
  constexpr int f = std::is_same_v<S, double> ? 2 : 1;
  __m256i m;
  if constexpr (std::is_same_v<S, double>)
    m = _mm256_castpd_si256(static_cast<typename Mask<S>::register_type>(near_x_axis));
  else
    m = _mm256_castps_si256(static_cast<typename Mask<S>::register_type>(near_x_axis));
  const __m256i flip =
      _mm256_add_epi32(_mm256_and_si256(m, _mm256_set1_epi32(f)), _mm256_set1_epi32(f));
  return _mm256_xor_si256(s, flip);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE Vec<S> lookup(const Vec<S>& table, const SlotIndex& s) noexcept {
  if constexpr (std::is_same_v<S, double>)
    return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(table), s));
  else
    return _mm256_permutevar8x32_ps(table, s);
}
#endif
#else
template <class S>
using Vec = S;
template <class S>
using Mask = bool;
template <class S>
inline constexpr std::size_t width = 1;

template <class S>
BALCAL_DETAIL_BATCH_INLINE S load(const S* p) noexcept {
  return *p;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE void store(S* p, S v) noexcept {
  *p = v;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S fmadd(S a, S b, S c) noexcept {
  return a * b + c;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S fnmadd(S a, S b, S c) noexcept {
  return c - a * b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S vsel(bool m, S a, S b) noexcept {
  return m ? a : b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S keep_where(bool m, S a) noexcept {
  return m ? a : S(0);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S zero_where(bool m, S a) noexcept {
  return m ? S(0) : a;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S add_where(bool m, S a, S b) noexcept {
  return m ? a + b : a;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S sub_where(bool m, S a, S b) noexcept {
  return m ? a - b : a;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE bool mand(bool a, bool b) noexcept {
  return a && b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE bool mor(bool a, bool b) noexcept {
  return a || b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE bool all_of(bool m) noexcept {
  return m;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S vabs(S v) noexcept {
  return std::abs(v);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S vsqrt(S v) noexcept {
  return std::sqrt(v);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S vmin(S a, S b) noexcept {
  return a < b ? a : b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S vmax(S a, S b) noexcept {
  return a > b ? a : b;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S vfloor(S v) noexcept {
  return std::floor(v);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE S or_sign(S a, S s) noexcept {
  return std::copysign(a, s);
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE void store_mask(bool* p, bool m) noexcept {
  *p = m;
}
template <class S>
BALCAL_DETAIL_BATCH_INLINE void store_stream(S* p, S v) noexcept {
  *p = v;
}
BALCAL_DETAIL_BATCH_INLINE void stream_fence() noexcept {}
inline constexpr bool can_stream = false;
#endif
#if !(BALCAL_BATCH_SIMD && (defined(__AVX512F__) || defined(__AVX2__)))
// No lane permutes (SSE2, NEON, scalar): the quadrant rules take the general path; declared only
// so that the branch they would take compiles (it is discarded).
inline constexpr bool lane_lookup = false;
struct SlotIndex {};
template <class S>
SlotIndex slot_of(const Vec<S>& ux, const Vec<S>& uy) noexcept;
template <class S>
SlotIndex neighbour_slot(const SlotIndex& s, const Mask<S>& near_x_axis) noexcept;
template <class S>
Vec<S> lookup(const Vec<S>& table, const SlotIndex& s) noexcept;
template <class S>
Vec<S> slot_table(const std::array<S, 4>& q) noexcept;
#endif

// ---- atan, atan2 ----------------------------------------------------------------------------

/// Horner's scheme.
template <class S, class V, std::size_t N>
BALCAL_DETAIL_BATCH_INLINE V horner(const V& s, const std::array<S, N>& c) noexcept {
  V p(c[N - 1]);
  for (std::size_t k = N - 1; k-- > 0;) p = fmadd<S>(p, s, V(c[k]));
  return p;
}

/// tan(π/8) = √2 − 1, the bound of the reduced atan argument.
template <class S>
inline constexpr S tan_pi_8 = static_cast<S>(0.4142135623730950488016887242096980786L);

/// Octant reduction of atan(n/d), 0 ≤ n ≤ d, d > 0, before the division: where n/d > tan(π/8),
/// atan(n/d) = π/4 + atan((n − d)/(n + d)), whose argument lies in [−tan(π/8), 0]. Returns the
/// lanes that take that branch (45° to be added), the numerator and denominator in num, den.
template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE auto reduce_atan(const V& n, const V& d, V& num, V& den) noexcept {
  const auto big = n > V(tan_pi_8<S>) * d;
  num = sub_where<S>(big, n, d);
  den = add_where<S>(big, d, n);
  return big;
}

/// base + scale·atan(t) for |t| ≤ tan(π/8) (a few ulps beyond are fine; garbage, never a trap,
/// further out), `q` one of AtanTables. Horner's scheme (11 terms in double, 5 in float;
/// Estrin's was no faster: bench/README.md, "Tried and not used").
template <class S, class V, std::size_t N>
BALCAL_DETAIL_BATCH_INLINE V atan_scaled_add(const V& t, const std::array<S, N>& q,
                                             const V& base) noexcept {
  const V s = fmadd<S>(t, t, V(AtanPoly<S>::s_min));
  return fmadd<S>(t, horner<S>(s, q), base);
}

/// atan(t) in radians, t in [0, 1] (the reduction and the polynomial, with its own division).
template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE V atan01(const V& t) noexcept {
  V num, den;
  const auto big = reduce_atan<S>(t, V(S(1)), num, den);
  const V base = keep_where<S>(big, V(std::numbers::pi_v<S> / S(4)));
  return atan_scaled_add<S>(num / den, AtanTables<S>::rad, base);
}

/// atan2(y, x) in radians, (−π, π]: the arithmetic of one solve_core() angle (reduction, division,
/// polynomial, fix-ups) in radians. Precondition: (x, y) ≠ (0, 0), finite.
template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE V atan2v(const V& y, const V& x) noexcept {
  constexpr S pi = std::numbers::pi_v<S>;
  const V ax = vabs<S>(x);
  const V ay = vabs<S>(y);
  V num, den;
  const auto big = reduce_atan<S>(vmin<S>(ax, ay), vmax<S>(ax, ay), num, den);
  V a = atan_scaled_add<S>(num / den, AtanTables<S>::rad, keep_where<S>(big, V(pi / S(4))));
  a = vsel<S>(ay > ax, V(pi / S(2)) - a, a);
  a = vsel<S>(x < V(S(0)), V(pi) - a, a);
  return or_sign<S>(a, y);
}

// ---- the per-vector solve --------------------------------------------------------------------

/// I and T (degrees) of G = (gx, gy, gz) with h2 = gx² + gy², valid where the fast-path mask is
/// set. Each angle is atan of min/max of two magnitudes, octant-reduced (reduce_atan()) before
/// its division. Two divisions, not one shared reciprocal r = 1/(d₁·d₂) (t₁ = n₁·d₂·r, ...): the
/// five multiplications that sharing costs are dearer than the second division, measured with
/// AVX2 and AVX-512 (docs/batch.md), and each t is then correctly rounded. The quadrant fix-ups
/// are masked subtractions: 90° − a, 180° − a, and 360° − a for gy < 0 (360° itself becomes 0).
template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE void solve_core(const V& gx, const V& gy, const V& gz, const V& h2,
                                           V& inc_deg, V& tf_deg) noexcept {
  const V h = vsqrt<S>(h2);
  const V ax = vabs<S>(gx);
  const V ay = vabs<S>(gy);
  const V az = vabs<S>(gz);
  V n1, d1, n2, d2;
  const auto big1 = reduce_atan<S>(vmin<S>(h, az), vmax<S>(h, az), n1, d1);
  const auto big2 = reduce_atan<S>(vmin<S>(ax, ay), vmax<S>(ax, ay), n2, d2);
  const V t1 = n1 / d1;
  const V t2 = n2 / d2;
  const V zero(S(0));
  const V deg45(S(45));
  V a1 = atan_scaled_add<S>(t1, AtanTables<S>::deg, keep_where<S>(big1, deg45));
  V a2 = atan_scaled_add<S>(t2, AtanTables<S>::deg, keep_where<S>(big2, deg45));
  a1 = vsel<S>(h > az, V(S(90)) - a1, a1);
  inc_deg = vsel<S>(gz < zero, V(S(180)) - a1, a1);
  a2 = vsel<S>(ay > ax, V(S(90)) - a2, a2);
  a2 = vsel<S>(gx < zero, V(S(180)) - a2, a2);
  const V t = vsel<S>(gy < zero, V(S(360)) - a2, a2);
  tf_deg = zero_where<S>(t >= V(S(360)), t);
}

/// Toolface only (degrees, [0°, 360°]: 360 is left for the caller's edge test), for the sector
/// choice: one division, one polynomial.
template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE V toolface_deg_only(const V& gx, const V& gy) noexcept {
  const V ax = vabs<S>(gx);
  const V ay = vabs<S>(gy);
  V n, d;
  const auto big = reduce_atan<S>(vmin<S>(ax, ay), vmax<S>(ax, ay), n, d);
  const V zero(S(0));
  V a = atan_scaled_add<S>(n / d, AtanTables<S>::deg, keep_where<S>(big, V(S(45))));
  a = vsel<S>(ay > ax, V(S(90)) - a, a);
  a = vsel<S>(gx < zero, V(S(180)) - a, a);
  return vsel<S>(gy < zero, V(S(360)) - a, a);
}

/// Fast-path mask of G: finite, in range, and clear of the toolface threshold.
template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE auto regular_mask(const V& h2, const V& n2) noexcept {
  using L = Limits<S>;
  return mand<S>(mand<S>(h2 > V(L::k_regular) * n2, n2 >= V(L::n2_min)), n2 <= V(L::n2_max));
}

/// none: no correction; matrix: one matrix (mean, least squares); sector: the sector rule with
/// any sectors (toolface by the polynomial atan); quadrant: the sector rule with the four
/// quadrants from 0° (EABC: signs, no atan); blend: the blend rule on quadrants (EABC-blend);
/// scalar: every lane on the scalar path (the blend rule on other sectors).
enum class Mode { none, matrix, sector, quadrant, blend, scalar };

/// A correction unpacked for the kernel: row-major coefficients, broadcast per vector.
template <class S>
struct Params {
  const Correction<S>* correction = nullptr;
  std::array<S, 9> c{};  // matrix(), row-major
  int groups = 0;
  std::array<std::array<S, 9>, max_design_groups> gc{};
  S origin_deg = 0;
  S width_deg = 360;
  S inv_width = S(1) / S(360);
  Mode mode = Mode::matrix;
  /// Quadrant sector rule: a lane is clear of a quadrant edge when min(u_x², u_y²) >
  /// quadrant_margin2·|u|², u = matrix()·M; nearer, the scalar path decides the quadrant, so it
  /// is Correction::sector_of()'s although u is rounded differently (FMA). 16ε·κ bounds twice
  /// that rounding relative to |u|, κ = ‖|C̄|·|C̄⁻¹|‖_∞ (infinite: every lane to the scalar path).
  S quadrant_margin2 = 0;
  /// Quadrant rules with lane lookups: a lane is on the fast path when min(u_x², u_y²) >
  /// edge_margin2·|G|², G the lane's corrected vector (C_q·M, or the blend of two). That is
  /// min(u_x², u_y²) > m·|u|² with m = max(quadrant_margin2, Limits::k_regular) for the sector
  /// rule (clear of the edges, and the toolface of u defined), m = Limits::k_regular for the
  /// blend (continuous across the edges), weighed against |G|² through |u|² ≤ β·|G|²
  /// (make_params()): edge_margin2 = m·β. |G|² is computed anyway, so u_z is not needed.
  S edge_margin2 = 0;
  /// Blend rule: ½/tan(half-width) (Correction's ν = ½ − |tan δ|·slope).
  S blend_slope = 0;
};

template <class S>
inline std::array<S, 9> row_major(const Matrix3<S>& m) noexcept {
  std::array<S, 9> a{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) a[static_cast<std::size_t>(3 * i + j)] = m(i, j);
  }
  return a;
}

template <class S>
inline Params<S> make_params(const Correction<S>* c) noexcept {
  Params<S> p;
  p.correction = c;
  if (c == nullptr) return p;
  p.c = row_major(c->matrix());
  const bool sectors = c->rule() == CombineRule::sector || c->rule() == CombineRule::blend;
  if (sectors && c->group_count() >= 1) {
    p.groups = c->group_count();
    for (int g = 0; g < p.groups; ++g)
      p.gc[static_cast<std::size_t>(g)] = row_major(c->group_matrix(g));
    p.origin_deg = c->sector_origin_deg();
    p.width_deg = S(360) / static_cast<S>(p.groups);
    p.inv_width = S(1) / p.width_deg;
    if (c->rule() == CombineRule::blend) {
      p.mode = c->quadrant_sectors() ? Mode::blend : Mode::scalar;
      p.blend_slope = S(0.5) / std::tan(deg_to_rad(c->blend_half_width_deg()));
    } else {
      p.mode = c->quadrant_sectors() ? Mode::quadrant : Mode::sector;
    }
    const Matrix3<S> inv = c->matrix().inverse();
    const S kappa = (c->matrix().cwiseAbs() * inv.cwiseAbs()).rowwise().sum().maxCoeff();
    const S margin = S(16) * std::numeric_limits<S>::epsilon() * kappa;
    p.quadrant_margin2 =
        std::isfinite(margin) ? margin * margin : std::numeric_limits<S>::infinity();
    // β bounds |u|²/|G|² for every matrix C_ν = (1 − ν)·C_q + ν·C_n a lane can get (ν = 0:
    // the sector rule): u = C̄·C_ν⁻¹·G = [I + (C_ν − C̄)·C̄⁻¹]⁻¹·G, and ‖(C_ν − C̄)·C̄⁻¹‖ ≤ ρ =
    // max_q ‖(C_q − C̄)·C̄⁻¹‖_F by convexity, so |u| ≤ |G|/(1 − ρ). `reach` bounds |c̄_ij·m_j|/|G|
    // (|M| ≤ ‖C̄⁻¹‖·|G|/(1 − ρ)), so that u cannot overflow while |G|² ≤ Limits::n2_max.
    const Matrix3<S> mean_inv = c->matrix().inverse();
    S rho = 0;
    S kappa_q = 0;
    for (int g = 0; g < p.groups; ++g) {
      const Matrix3<S>& cq = c->group_matrix(g);
      rho = std::max(rho, ((cq - c->matrix()) * mean_inv).norm());
      kappa_q =
          std::max(kappa_q, (cq.cwiseAbs() * cq.inverse().cwiseAbs()).rowwise().sum().maxCoeff());
    }
    // The rounding of G (relative, as for quadrant_margin2), on top.
    const S grow = (S(1) + S(64) * std::numeric_limits<S>::epsilon() * kappa_q) / (S(1) - rho);
    const S beta = grow * grow;
    const S reach = c->matrix().cwiseAbs().maxCoeff() * mean_inv.norm() * grow;
    const S reach_max = std::is_same_v<S, double> ? S(0x1p+400) : S(0x1p+50f);
    const S m = p.mode == Mode::blend ? Limits<S>::k_regular
                                      : std::max(p.quadrant_margin2, Limits<S>::k_regular);
    p.edge_margin2 = rho < S(1) && std::isfinite(m * beta) && reach < reach_max
                         ? m * beta
                         : std::numeric_limits<S>::infinity();
  }
  return p;
}

template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE void mat_vec(const std::array<V, 9>& c, const V& mx, const V& my,
                                        const V& mz, V& gx, V& gy, V& gz) noexcept {
  gx = fmadd<S>(c[0], mx, fmadd<S>(c[1], my, c[2] * mz));
  gy = fmadd<S>(c[3], mx, fmadd<S>(c[4], my, c[5] * mz));
  gz = fmadd<S>(c[6], mx, fmadd<S>(c[7], my, c[8] * mz));
}

template <class S, class V>
BALCAL_DETAIL_BATCH_INLINE std::array<V, 9> broadcast(const std::array<S, 9>& c) noexcept {
  std::array<V, 9> v;
  for (std::size_t k = 0; k < 9; ++k) v[k] = V(c[k]);
  return v;
}

/// Solves one sample on the scalar path (the reference semantics).
template <class S, Mode mode>
inline AttitudeDeg<S> solve_one(const Params<S>& p, S x, S y, S z) noexcept {
  const Vector3<S> m(x, y, z);
  if constexpr (mode == Mode::none) {
    return solve_attitude_deg<S>(m);
  } else {
    return solve_attitude_deg<S>(p.correction->apply(m));
  }
}

/// Redoes the lanes without `regular[j]` on the scalar path (rare: kept out of the hot loop).
template <class S, Mode mode>
BALCAL_DETAIL_BATCH_COLD void fix_lanes(const Params<S>& p, const bool* regular, const S* x,
                                        const S* y, const S* z, S* inc, S* tf, AttitudeStatus* st,
                                        std::size_t n, BatchCounts& counts) noexcept {
  for (std::size_t j = 0; j < n; ++j) {
    if (regular[j]) continue;
    const AttitudeDeg<S> a = solve_one<S, mode>(p, x[j], y[j], z[j]);
    if (inc != nullptr) inc[j] = a.inclination_deg;
    if (tf != nullptr) tf[j] = a.toolface_deg;
    if (st != nullptr) st[j] = a.status;
    --counts.ok;
    counts.add(a.status);
  }
}

/// Which outputs a loop writes, fixed at compile time (Outs::runtime: tested per vector).
struct Outs {
  static constexpr int runtime = -1;
  static constexpr int inc = 1, tf = 2, st = 4;
};

/// Solves n ≤ width samples from x, y, z (each readable for `width` values) into the outputs
/// (each writable for n values, or null). Lanes the fast path does not cover are redone by
/// solve_one() (fix_lanes(): one less in counts.ok, their status counted); the caller adds the n
/// samples to counts.ok. kOut ≥ 0: the outputs written (Outs bits; the others are null) and kStream
/// the streamed ones (bit 0 I, bit 1 T), known at compile time; Outs::runtime: from the pointers
/// and `stream`.
template <class S, Mode mode, int kOut = Outs::runtime, int kStream = Outs::runtime>
BALCAL_DETAIL_BATCH_INLINE void solve_vector(const Params<S>& p, const std::array<Vec<S>, 9>& cv,
                                             const std::array<Vec<S>, 9>* gv, const S* x,
                                             const S* y, const S* z, S* inc, S* tf,
                                             AttitudeStatus* st, std::size_t n, bool full,
                                             unsigned stream, BatchCounts& counts) noexcept {
  using V = Vec<S>;
  constexpr std::size_t W = width<S>;
  const V mx = load(x);
  const V my = load(y);
  const V mz = load(z);
  V gx, gy, gz;
  auto extra = Mask<S>(true);
  constexpr bool lookups = (mode == Mode::quadrant || mode == Mode::blend) && lane_lookup;
  // Quadrant rules with lane lookups: min(u_x², u_y²), times |G|²/|G_scaled|² for the blend.
  [[maybe_unused]] V clear2;
  if constexpr (mode == Mode::none) {
    gx = mx;
    gy = my;
    gz = mz;
  } else if constexpr (mode == Mode::matrix) {
    mat_vec<S>(cv, mx, my, mz, gx, gy, gz);
  } else if constexpr (mode == Mode::scalar) {
    gx = mx;
    gy = my;
    gz = mz;
    extra = Mask<S>(false);
  } else if constexpr (lookups) {
    // Each lane's quadrant matrix by lane lookups (gv[0]: the slot tables), one product. Only
    // u_x and u_y of u = matrix()·M are needed: the edge test below weighs them against |G|².
    const V ux = fmadd<S>(cv[0], mx, fmadd<S>(cv[1], my, cv[2] * mz));
    const V uy = fmadd<S>(cv[3], mx, fmadd<S>(cv[4], my, cv[5] * mz));
    const SlotIndex slot = slot_of<S>(ux, uy);
    std::array<V, 9> own;
    for (std::size_t k = 0; k < 9; ++k) own[k] = lookup<S>(gv[0][k], slot);
    mat_vec<S>(own, mx, my, mz, gx, gy, gz);
    if constexpr (mode == Mode::quadrant) {
      clear2 = vmin<S>(ux * ux, uy * uy);
    } else {
      // The neighbour across the nearer edge and ν = max(0, ½ − slope·lo/hi), lo/hi = |tan δ|
      // (Correction::weights_of()). The attitude does not depend on |G|, so G is solved scaled
      // by hi: hi·G = (hi − w)·G_own + w·G_nb, w = max(0, ½·hi − slope·lo): no division.
      const V ax = vabs<S>(ux);
      const V ay = vabs<S>(uy);
      // The operands' order makes a NaN in either reach lo·hi (a NaN lane returns the second).
      const V lo = vmin<S>(ax, ay);
      const V hi = vmax<S>(ay, ax);
      const SlotIndex across = neighbour_slot<S>(slot, ay < ax);
      std::array<V, 9> nb;
      for (std::size_t k = 0; k < 9; ++k) nb[k] = lookup<S>(gv[0][k], across);
      V nx, ny, nz;
      mat_vec<S>(nb, mx, my, mz, nx, ny, nz);
      const V w = vmax<S>(V(S(0)), fnmadd<S>(V(p.blend_slope), lo, V(S(0.5)) * hi));
      const V keep = hi - w;
      gx = fmadd<S>(w, nx, keep * gx);
      gy = fmadd<S>(w, ny, keep * gy);
      gz = fmadd<S>(w, nz, keep * gz);
      // hi·G is tested: min(u_x², u_y²)·hi² = (lo·hi)².
      const V lohi = lo * hi;
      clear2 = lohi * lohi;
    }
  } else if constexpr (mode == Mode::quadrant || mode == Mode::blend) {
    // The quadrant of u = matrix()·M from the signs of u_x, u_y (Correction::sector_of()), as
    // two bits: x_pos for quadrants 0 and 3, y_pos for 0 and 1.
    V ux, uy, uz;
    mat_vec<S>(cv, mx, my, mz, ux, uy, uz);
    const V ux2 = ux * ux;
    const V uy2 = uy * uy;
    const V uh2 = ux2 + uy2;
    const V un2 = fmadd<S>(uz, uz, uh2);
    const V zero(S(0));
    const auto x_pos = mor<S>(ux > zero, mand<S>(ux == zero, uy < zero));
    const auto y_pos = mor<S>(uy > zero, mand<S>(uy == zero, ux > zero));
    // Every group's G_g = C_g·M, then the one of each lane's quadrant.
    std::array<std::array<V, 3>, 4> d;
    for (std::size_t g = 0; g < 4; ++g) mat_vec<S>(gv[g], mx, my, mz, d[g][0], d[g][1], d[g][2]);
    const auto pick = [&d](const auto& xp, const auto& yp, std::size_t k) {
      return vsel<S>(xp, vsel<S>(yp, d[0][k], d[3][k]), vsel<S>(yp, d[1][k], d[2][k]));
    };
    V own[3];
    for (std::size_t k = 0; k < 3; ++k) own[k] = pick(x_pos, y_pos, k);
    if constexpr (mode == Mode::quadrant) {
      gx = own[0];
      gy = own[1];
      gz = own[2];
      extra = mand<S>(regular_mask<S>(uh2, un2), vmin<S>(ux2, uy2) > V(p.quadrant_margin2) * un2);
    } else {
      // Blend: the nearer edge is the axis of the smaller |component|; across it the neighbour.
      // ν = max(0, ½ − r·slope), r = min/max of |u_x|, |u_y| = |tan δ| (Correction::weights_of()).
      const V ax = vabs<S>(ux);
      const V ay = vabs<S>(uy);
      // x_neg, y_neg: the complements of x_pos, y_pos (u ≠ 0); no mask negation (see or_sign()).
      const auto x_neg = mor<S>(ux < zero, mand<S>(ux == zero, uy > zero));
      const auto y_neg = mor<S>(uy < zero, mand<S>(uy == zero, ux < zero));
      const auto near_x_axis = ay < ax;  // the edge at 0° or 180°: the neighbour flips y
      const auto near_y_axis = ay >= ax;
      const auto nb_x = mor<S>(mand<S>(near_x_axis, x_pos), mand<S>(near_y_axis, x_neg));
      const auto nb_y = mor<S>(mand<S>(near_x_axis, y_neg), mand<S>(near_y_axis, y_pos));
      const V nu =
          vmax<S>(zero, V(S(0.5)) - (vmin<S>(ax, ay) / vmax<S>(ax, ay)) * V(p.blend_slope));
      gx = fmadd<S>(nu, pick(nb_x, nb_y, 0) - own[0], own[0]);
      gy = fmadd<S>(nu, pick(nb_x, nb_y, 1) - own[1], own[1]);
      gz = fmadd<S>(nu, pick(nb_x, nb_y, 2) - own[2], own[2]);
      extra = regular_mask<S>(uh2, un2);
    }
  } else {
    // Sector: toolface of matrix()·M chooses the group matrix (Correction::sector_of()).
    V ux, uy, uz;
    mat_vec<S>(cv, mx, my, mz, ux, uy, uz);
    const V uh2 = fmadd<S>(uy, uy, ux * ux);
    const V un2 = fmadd<S>(uz, uz, uh2);
    const V t0 = toolface_deg_only<S>(ux, uy);
    V a = t0 - V(p.origin_deg);
    a = a - V(S(360)) * vfloor<S>(a * V(S(1) / S(360)));
    const V q = a * V(p.inv_width);
    V gi = vfloor<S>(q);
    const V f = q - gi;
    const V dist = vmin<S>(f, V(S(1)) - f) * V(p.width_deg);
    // Clear of the edge: dist > a + b·|U|/hypot(ux, uy), i.e. (dist − a)²·h² > b²·|U|², no sqrt.
    constexpr S a_m = Limits<S>::sector_margin_abs;
    constexpr S b2 = Limits<S>::sector_margin_rel * Limits<S>::sector_margin_rel;
    const V da = dist - V(a_m);
    const auto clear = mand<S>(da > V(S(0)), da * da * uh2 > V(b2) * un2);
    extra = mand<S>(regular_mask<S>(uh2, un2), clear);
    gi = vmin<S>(vmax<S>(gi, V(S(0))), V(static_cast<S>(p.groups - 1)));
    std::array<V, 9> m = gv[0];
    for (int g = 1; g < p.groups; ++g) {
      const auto sel = gi == V(static_cast<S>(g));
      const std::array<V, 9>& mg = gv[static_cast<std::size_t>(g)];
      for (std::size_t k = 0; k < 9; ++k) m[k] = vsel<S>(sel, mg[k], m[k]);
    }
    mat_vec<S>(m, mx, my, mz, gx, gy, gz);
  }
  const V h2 = fmadd<S>(gy, gy, gx * gx);
  const V n2 = fmadd<S>(gz, gz, h2);
  if constexpr (lookups) {
    // Clear of the axes: min(u_x², u_y²) > edge_margin2·|G|². It implies the toolface of u is
    // defined (Correction::weights_of() uses the groups) and, for the sector rule, that the signs
    // are Correction::sector_of()'s. A NaN or infinite M fails it through |G|²; a finite M whose
    // u overflows while G stays in the fast path's range cannot occur (make_params()), and the
    // blend's lo·hi carries a NaN of u.
    extra = clear2 > V(p.edge_margin2) * n2;
  }
  const auto regular = mand<S>(regular_mask<S>(h2, n2), extra);
  V inc_v, tf_v;
  solve_core<S>(gx, gy, gz, h2, inc_v, tf_v);
  const bool has_inc = kOut == Outs::runtime ? inc != nullptr : (kOut & Outs::inc) != 0;
  const bool has_tf = kOut == Outs::runtime ? tf != nullptr : (kOut & Outs::tf) != 0;
  const bool has_st = kOut == Outs::runtime ? st != nullptr : (kOut & Outs::st) != 0;
  const unsigned strm = kStream == Outs::runtime ? stream : static_cast<unsigned>(kStream);
  if (full) {
    if (has_inc) {
      if (strm & 1u)
        store_stream(inc, inc_v);
      else
        store(inc, inc_v);
    }
    if (has_tf) {
      if (strm & 2u)
        store_stream(tf, tf_v);
      else
        store(tf, tf_v);
    }
    if (has_st) std::fill_n(st, W, AttitudeStatus::ok);
  } else {
    alignas(64) std::array<S, W> bi;
    alignas(64) std::array<S, W> bt;
    store(bi.data(), inc_v);
    store(bt.data(), tf_v);
    for (std::size_t j = 0; j < n; ++j) {
      if (inc != nullptr) inc[j] = bi[j];
      if (tf != nullptr) tf[j] = bt[j];
      if (st != nullptr) st[j] = AttitudeStatus::ok;
    }
  }
  if (all_of<S>(regular)) [[likely]]
    return;
  std::array<bool, W> lanes;
  store_mask<S>(lanes.data(), regular);
  fix_lanes<S, mode>(p, lanes.data(), x, y, z, inc, tf, st, n, counts);
}

/// Whether a call over n samples writes its outputs with streaming stores: only where one
/// vector of S is a whole 64-byte cache line (AVX-512). With 32-byte vectors the kernel writes a
/// line's two halves a loop pass apart; on AMD Zen 3 (AVX2) it then ran at 0.6 of its speed with
/// ordinary stores, while a streaming copy alone did not slow down (bench/README.md, "Tried and
/// not used").
template <class S>
BALCAL_DETAIL_BATCH_INLINE bool wants_stream([[maybe_unused]] std::size_t n) noexcept {
  if constexpr (sizeof(Vec<S>) < 64 || BALCAL_BATCH_STREAM_MIN_SAMPLES == 0)
    return false;
  else
    return n >= std::size_t(BALCAL_BATCH_STREAM_MIN_SAMPLES);
}

/// Structure-of-arrays kernel over n samples. The last, partial vector is solved through a
/// padded copy by the same vector code, so every sample takes the same arithmetic wherever it
/// sits in a batch (hence identical results for any split over threads).
template <class S, Mode mode>
inline BatchCounts solve_soa(const Params<S>& p, const S* x, const S* y, const S* z, S* inc, S* tf,
                             AttitudeStatus* st, std::size_t n, bool want_stream,
                             [[maybe_unused]] bool prefetch = true) noexcept {
  constexpr std::size_t W = width<S>;
  const std::array<Vec<S>, 9> cv = broadcast<S, Vec<S>>(p.c);
  // Sector rule: the group matrices, broadcast once.
  constexpr bool grouped = mode == Mode::sector || mode == Mode::quadrant || mode == Mode::blend;
  std::array<std::array<Vec<S>, 9>, grouped ? max_design_groups : 1> gv;
  if constexpr ((mode == Mode::quadrant || mode == Mode::blend) && lane_lookup) {
    // Quadrant rules with lane lookups: gv[0][k], coefficient k of the four quadrant matrices.
    for (std::size_t k = 0; k < 9; ++k)
      gv[0][k] = slot_table<S>({p.gc[0][k], p.gc[1][k], p.gc[2][k], p.gc[3][k]});
  } else if constexpr (grouped) {
    for (int g = 0; g < p.groups; ++g)
      gv[static_cast<std::size_t>(g)] = broadcast<S, Vec<S>>(p.gc[static_cast<std::size_t>(g)]);
  }
  BatchCounts counts;
  // Samples [i, i + k), k < W, through a padded copy: the same vector code as full vectors.
  const auto partial = [&](std::size_t i, std::size_t k) {
    alignas(64) std::array<S, W> bx;
    alignas(64) std::array<S, W> by;
    alignas(64) std::array<S, W> bz;
    bx.fill(S(0));
    by.fill(S(0));
    bz.fill(S(1));
    std::copy_n(x + i, k, bx.data());
    std::copy_n(y + i, k, by.data());
    std::copy_n(z + i, k, bz.data());
    solve_vector<S, mode>(p, cv, gv.data(), bx.data(), by.data(), bz.data(),
                          inc ? inc + i : nullptr, tf ? tf + i : nullptr, st ? st + i : nullptr, k,
                          false, 0u, counts);
    counts.ok += k;
  };
  std::size_t i = 0;
  unsigned stream = 0;
  if constexpr (can_stream && W > 1) {
    S* const ref = inc != nullptr ? inc : tf;
    const auto addr = reinterpret_cast<std::uintptr_t>(ref);
    if (want_stream && ref != nullptr && addr % sizeof(S) == 0) {
      // Peel up to W − 1 samples so that the streamed outputs start on a vector boundary.
      const std::size_t mis = (addr / sizeof(S)) % W;
      const std::size_t peel = mis == 0 ? 0 : W - mis;
      if (peel > 0) partial(0, peel);
      i = peel;
      const auto aligned = [](const S* q) {
        return reinterpret_cast<std::uintptr_t>(q) % (W * sizeof(S)) == 0;
      };
      if (inc != nullptr && aligned(inc + i)) stream |= 1u;
      if (tf != nullptr && aligned(tf + i)) stream |= 2u;
    }
  }
  // The full vectors. The loop is compiled separately for the usual outputs (I and T, with or
  // without the statuses, all streamed or none): testing the pointers and the stream flags per
  // vector cost up to 14 % with AVX2. Other combinations take the run-time tests.
  // The loop reads only its own locals: through the closure's references the compiler reloaded
  // every pointer, flag and count on each vector (fix_lanes(), an opaque call, might change them),
  // about 30 scalar instructions per vector. The counts of a vector's ok samples are added after
  // the loop (fix_lanes() subtracts those it redoes).
  const auto full_vectors = [&](const std::size_t i0, auto out_tag, auto stream_tag) {
    constexpr int kOut = decltype(out_tag)::value;
    constexpr int kStream = decltype(stream_tag)::value;
    const Params<S>& pl = p;
    const std::array<Vec<S>, 9>& cl = cv;
    const std::array<Vec<S>, 9>* const gl = gv.data();
    const S* const xl = x;
    const S* const yl = y;
    const S* const zl = z;
    S* const il = inc;
    S* const tl = tf;
    AttitudeStatus* const sl = st;
    const std::size_t nl = n;
    const unsigned streaml = stream;
    BatchCounts& cnt = counts;
    [[maybe_unused]] const bool ahead_wanted = prefetch && n > BALCAL_BATCH_PREFETCH;
    std::size_t i = i0;
    for (; i + W <= nl; i += W) {
#if BALCAL_BATCH_PREFETCH > 0 && (defined(__GNUC__) || defined(__clang__))
      if (ahead_wanted) {  // a small batch: nothing ahead to fetch
        // Inputs a few kilobytes ahead: the loop is busy enough that the hardware prefetcher alone
        // falls behind on large batches (measured: computing and loading then hardly overlap).
        // Past the end a prefetch is harmless (a hint, no fault); the address is computed as an
        // integer, since a pointer beyond the array would not be valid C++.
        const auto ahead = [](const S* q) {
          return reinterpret_cast<const void*>(reinterpret_cast<std::uintptr_t>(q) +
                                               BALCAL_BATCH_PREFETCH * sizeof(S));
        };
        __builtin_prefetch(ahead(xl + i), 0, BALCAL_BATCH_PREFETCH_LOCALITY);
        __builtin_prefetch(ahead(yl + i), 0, BALCAL_BATCH_PREFETCH_LOCALITY);
        __builtin_prefetch(ahead(zl + i), 0, BALCAL_BATCH_PREFETCH_LOCALITY);
      }
#endif
      if constexpr (kOut == Outs::runtime) {
        solve_vector<S, mode>(pl, cl, gl, xl + i, yl + i, zl + i, il ? il + i : nullptr,
                              tl ? tl + i : nullptr, sl ? sl + i : nullptr, W, true, streaml, cnt);
      } else {
        solve_vector<S, mode, kOut, kStream>(pl, cl, gl, xl + i, yl + i, zl + i, il + i, tl + i,
                                             (kOut & Outs::st) ? sl + i : nullptr, W, true, streaml,
                                             cnt);
      }
    }
    cnt.ok += i - i0;
    return i;
  };
  using IT = std::integral_constant<int, Outs::inc | Outs::tf>;
  using ITS = std::integral_constant<int, Outs::inc | Outs::tf | Outs::st>;
  using Rt = std::integral_constant<int, Outs::runtime>;
  using NoStream = std::integral_constant<int, 0>;
  using Stream = std::integral_constant<int, 3>;
  if (inc != nullptr && tf != nullptr && (stream == 0 || stream == 3)) {
    if (st != nullptr) {
      if (stream == 0)
        i = full_vectors(i, ITS{}, NoStream{});
      else
        i = full_vectors(i, ITS{}, Stream{});
    } else {
      if (stream == 0)
        i = full_vectors(i, IT{}, NoStream{});
      else
        i = full_vectors(i, IT{}, Stream{});
    }
  } else {
    i = full_vectors(i, Rt{}, Rt{});
  }
  if (i < n) partial(i, n - i);
  if (stream != 0) stream_fence();
  return counts;
}

/// Array-of-structures kernel: blocks of `block` samples are transposed into stack buffers (in
/// L1) and solved by solve_soa().
template <class S, Mode mode>
inline BatchCounts solve_aos(const Params<S>& p, const S* xyz, S* inc, S* tf, AttitudeStatus* st,
                             std::size_t n) noexcept {
  constexpr std::size_t block = 512;
  alignas(64) std::array<S, block> bx;
  alignas(64) std::array<S, block> by;
  alignas(64) std::array<S, block> bz;
  BatchCounts counts;
  const bool stream = wants_stream<S>(n);
  for (std::size_t i = 0; i < n; i += block) {
    const std::size_t k = std::min(block, n - i);
    const S* src = xyz + 3 * i;
    for (std::size_t j = 0; j < k; ++j) {
      bx[j] = src[3 * j];
      by[j] = src[3 * j + 1];
      bz[j] = src[3 * j + 2];
    }
    // No prefetch inside: the stack buffers are in L1 (measured: ahead of them it cost ~8 %).
    counts += solve_soa<S, mode>(p, bx.data(), by.data(), bz.data(), inc ? inc + i : nullptr,
                                 tf ? tf + i : nullptr, st ? st + i : nullptr, k, stream,
                                 /*prefetch=*/false);
  }
  return counts;
}

template <class S>
inline std::size_t checked_size(std::size_t n, const AttitudeColumns<S>& out) noexcept {
  assert(out.inclination_deg.empty() || out.inclination_deg.size() == n);
  assert(out.toolface_deg.empty() || out.toolface_deg.size() == n);
  assert(out.status.empty() || out.status.size() == n);
  // Never write past a span, even when the (compiled-out) asserts would have failed.
  if (!out.inclination_deg.empty()) n = std::min(n, out.inclination_deg.size());
  if (!out.toolface_deg.empty()) n = std::min(n, out.toolface_deg.size());
  if (!out.status.empty()) n = std::min(n, out.status.size());
  return n;
}

template <class S>
BALCAL_DETAIL_BATCH_INLINE S* data_or_null(std::span<S> s) noexcept {
  return s.empty() ? nullptr : s.data();
}

template <class S>
inline BatchCounts run_soa(const Correction<S>* c, VectorColumns<S> g,
                           AttitudeColumns<S> out) noexcept {
  assert(g.y.size() == g.x.size() && g.z.size() == g.x.size());
  const std::size_t n = checked_size(std::min({g.x.size(), g.y.size(), g.z.size()}), out);
  const Params<S> p = make_params(c);
  S* inc = data_or_null(out.inclination_deg);
  S* tf = data_or_null(out.toolface_deg);
  AttitudeStatus* st = data_or_null(out.status);
  if (c == nullptr)
    return solve_soa<S, Mode::none>(p, g.x.data(), g.y.data(), g.z.data(), inc, tf, st, n,
                                    wants_stream<S>(n));
  const auto run = [&](auto mode_tag) {
    return solve_soa<S, decltype(mode_tag)::value>(p, g.x.data(), g.y.data(), g.z.data(), inc, tf,
                                                   st, n, wants_stream<S>(n));
  };
  switch (p.mode) {
    case Mode::sector: return run(std::integral_constant<Mode, Mode::sector>{});
    case Mode::quadrant: return run(std::integral_constant<Mode, Mode::quadrant>{});
    case Mode::blend: return run(std::integral_constant<Mode, Mode::blend>{});
    case Mode::scalar: return run(std::integral_constant<Mode, Mode::scalar>{});
    default: break;
  }
  return solve_soa<S, Mode::matrix>(p, g.x.data(), g.y.data(), g.z.data(), inc, tf, st, n,
                                    wants_stream<S>(n));
}

template <class S>
inline BatchCounts run_aos(const Correction<S>* c, std::span<const Vector3<S>> g,
                           AttitudeColumns<S> out) noexcept {
  static_assert(sizeof(Vector3<S>) == 3 * sizeof(S), "Vector3 must be three packed scalars");
  const std::size_t n = checked_size(g.size(), out);
  const Params<S> p = make_params(c);
  const S* xyz = g.empty() ? nullptr : g.data()->data();
  S* inc = data_or_null(out.inclination_deg);
  S* tf = data_or_null(out.toolface_deg);
  AttitudeStatus* st = data_or_null(out.status);
  if (c == nullptr) return solve_aos<S, Mode::none>(p, xyz, inc, tf, st, n);
  switch (p.mode) {
    case Mode::sector: return solve_aos<S, Mode::sector>(p, xyz, inc, tf, st, n);
    case Mode::quadrant: return solve_aos<S, Mode::quadrant>(p, xyz, inc, tf, st, n);
    case Mode::blend: return solve_aos<S, Mode::blend>(p, xyz, inc, tf, st, n);
    case Mode::scalar: return solve_aos<S, Mode::scalar>(p, xyz, inc, tf, st, n);
    default: break;
  }
  return solve_aos<S, Mode::matrix>(p, xyz, inc, tf, st, n);
}

}  // namespace batch_detail
}  // namespace BALCAL_DETAIL_BATCH_NS
}  // namespace balcal
