#pragma once
/// \file detail/trig_kernel.hpp
/// The sine and cosine kernels on |x| ≤ π/4 behind sincos_deg_poly() (internals of angles.hpp,
/// double only): fdlibm's minimax polynomials. The polynomials in z = x² are templates over the
/// lane type T, a double or a SIMD batch of doubles (T(c) broadcasts, + − × lane by lane): the
/// app's turntable simulator evaluates the same operations in its vector lanes
/// (src/sim/turntable_geometry.hpp, src/isa/session_impl.hpp). No heap, no exceptions.

#include <cmath>

namespace balcal::detail {

namespace trig_kernel {

// fdlibm's minimax coefficients (Sun Microsystems 1993, k_sin.c and k_cos.c, also in musl and
// FreeBSD's libm): on |x| ≤ π/4, |sin(x)/x − (1 + S1·z + ... + S6·z⁶)| ≤ 2^−58 and
// |cos(x) − (1 − z/2 + C1·z² + ... + C6·z⁷)| ≤ 2^−58, z = x² (Remez, as their comments say).
// scripts/trig-coefficients checks the literals against fdlibm's bit patterns and recomputes the
// bounds with mpmath (2^−57.99 and 2^−59.83); tests/test_attitude.cpp measures the evaluation
// below against long double (0.72 and 0.76 ulp at most) and sincos_deg (1 ulp at most).
inline constexpr double S1 = -1.66666666666666324348e-01;
inline constexpr double S2 = 8.33333333332248946124e-03;
inline constexpr double S3 = -1.98412698298579493134e-04;
inline constexpr double S4 = 2.75573137070700676789e-06;
inline constexpr double S5 = -2.50507602534068634195e-08;
inline constexpr double S6 = 1.58969099521155010221e-10;
inline constexpr double C1 = 4.16666666666666019037e-02;
inline constexpr double C2 = -1.38888888888741095749e-03;
inline constexpr double C3 = 2.48015872894767294178e-05;
inline constexpr double C4 = -2.75573143513906633035e-07;
inline constexpr double C5 = 2.08757232129817482790e-09;
inline constexpr double C6 = -1.13596475577881948265e-11;

/// (sin(x) − x)/x³ as a polynomial in z = x², |x| ≤ π/4: S1 + S2·z + ... + S6·z⁵ (musl's
/// evaluation order).
template <class T>
[[nodiscard]] inline T sin_poly(const T& z) noexcept {
  const T w = z * z;
  const T r = T(S2) + z * (T(S3) + z * T(S4)) + z * w * (T(S5) + z * T(S6));
  return T(S1) + z * r;
}

/// (cos(x) − 1 + x²/2)/x² as a polynomial in z = x², |x| ≤ π/4: C1·z + C2·z² + ... + C6·z⁶
/// (musl's evaluation order).
template <class T>
[[nodiscard]] inline T cos_poly(const T& z) noexcept {
  const T w = z * z;
  return z * (T(C1) + z * (T(C2) + z * T(C3))) + w * w * (T(C4) + z * (T(C5) + z * T(C6)));
}

/// sin(x) for |x| ≤ π/4, within 1 ulp: x + x³·sin_poly(x²), with the sign of x (exact: the
/// sum has it anyway, but for x = −0 it would be +0).
[[nodiscard]] inline double sin_kernel(double x) noexcept {
  const double z = x * x;
  return std::copysign(x + (z * x) * sin_poly(z), x);
}

/// cos(x) for z = x², |x| ≤ π/4, within 1 ulp: w = 1 − z/2 rounded, plus its rounding error
/// (exact, Fast2Sum: 1 ≥ z/2) and the tail z·cos_poly(z).
template <class T>
[[nodiscard]] inline T cos_kernel_of_square(const T& z) noexcept {
  const T hz = T(0.5) * z;
  const T w = T(1.0) - hz;
  return w + (((T(1.0) - w) - hz) + z * cos_poly(z));
}

/// cos(x) for |x| ≤ π/4, within 1 ulp.
[[nodiscard]] inline double cos_kernel(double x) noexcept { return cos_kernel_of_square(x * x); }

}  // namespace trig_kernel

}  // namespace balcal::detail
