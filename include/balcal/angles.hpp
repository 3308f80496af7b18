#pragma once
/// \file angles.hpp
/// Degree/radian conversion, angle wrapping and a sine/cosine in degrees that is exact at
/// multiples of 90° (so the turntable's x-up, y-up and z-up positions give exact 0 and 1).

#include <cmath>
#include <numbers>

#include "balcal/detail/trig_kernel.hpp"

namespace balcal {

/// Degrees to radians.
template <class Scalar>
[[nodiscard]] constexpr Scalar deg_to_rad(Scalar deg) noexcept {
  return deg * (std::numbers::pi_v<Scalar> / Scalar(180));
}

/// Radians to degrees.
template <class Scalar>
[[nodiscard]] constexpr Scalar rad_to_deg(Scalar rad) noexcept {
  return rad * (Scalar(180) / std::numbers::pi_v<Scalar>);
}

/// Wraps an angle in degrees into [0°, 360°). Non-finite input is returned unchanged.
template <class Scalar>
[[nodiscard]] Scalar wrap_deg_360(Scalar deg) noexcept;

/// Wraps an angle in degrees into (−180°, 180°]: the convention for toolface errors dT.
/// Non-finite input is returned unchanged.
template <class Scalar>
[[nodiscard]] Scalar wrap_deg_180(Scalar deg) noexcept;

/// Sine and cosine of an angle in degrees.
template <class Scalar>
struct SinCos {
  Scalar sin;
  Scalar cos;
};

/// Sine and cosine of `deg` degrees. The argument is reduced in degrees (exactly, by fmod)
/// before conversion to radians, so multiples of 90° give exact 0 and ±1 and large angles
/// keep their accuracy.
template <class Scalar>
[[nodiscard]] SinCos<Scalar> sincos_deg(Scalar deg) noexcept;

/// sincos_deg() with the sine and cosine of the reduced angle by minimax polynomials instead of
/// the C library (double only; no libm call, for a program that evaluates many angles): the same
/// exact reduction to r in [−45°, 45°] and the same conversion x = deg_to_rad(r), then
/// sin_kernel(x) and cos_kernel(x) (detail/trig_kernel.hpp), each within 1 ulp of the true sine
/// and cosine of x (the C library's are within 1 ulp too: the two differ by at most 2 ulp;
/// measured: 1).
/// Multiples of 90° still give exact 0 and ±1. No branch on the data but the |deg| ≥ 360 and
/// non-finite cases of the reduction.
[[nodiscard]] SinCos<double> sincos_deg_poly(double deg) noexcept;

// ---------------------------------------------------------------------------------------------

template <class Scalar>
Scalar wrap_deg_360(Scalar deg) noexcept {
  // fmod(deg, 360) is deg itself in (−360, 360), as in wrap_deg_180: skipped there, the same value.
  Scalar r = deg;
  if (!(deg > Scalar(-360) && deg < Scalar(360))) {
    if (!std::isfinite(deg)) return deg;
    r = std::fmod(deg, Scalar(360));  // exact, in (−360, 360)
  }
  if (r < Scalar(0)) r += Scalar(360);
  // r + 360 may round up to exactly 360 for tiny negative r.
  if (r >= Scalar(360)) r = Scalar(0);
  return r;
}

template <class Scalar>
Scalar wrap_deg_180(Scalar deg) noexcept {
  // Not via wrap_deg_360: r + 360 would round a small negative r to a multiple of ulp(360).
  // fmod(deg, 360) is deg itself in (−360, 360), the usual case (a difference of two angles in
  // [0, 360)): skipping the call there gives the same value at a third of a statistic's cost.
  Scalar r = deg;
  if (!(deg > Scalar(-360) && deg < Scalar(360))) {
    if (!std::isfinite(deg)) return deg;
    r = std::fmod(deg, Scalar(360));  // exact, in (−360, 360)
  }
  // Both shifts are exact (Sterbenz): r − 360 for r in (180, 360), r + 360 for r in (−360, −180].
  if (r > Scalar(180)) {
    r -= Scalar(360);
  } else if (r <= Scalar(-180)) {
    r += Scalar(360);
  }
  return r;
}

template <class Scalar>
SinCos<Scalar> sincos_deg(Scalar deg) noexcept {
  // Reduce to r in [−45°, 45°] and a quadrant q, both exact in floating point.
  Scalar a = wrap_deg_360(deg);
  if (!std::isfinite(a)) return {a - a, a - a};  // NaN for NaN/Inf
  int q = static_cast<int>(std::floor((a + Scalar(45)) / Scalar(90)));
  Scalar r = a - Scalar(90) * static_cast<Scalar>(q);
  // sincos_deg_poly() below reduces by the same operations.
  const Scalar s = std::sin(deg_to_rad(r));
  const Scalar c = std::cos(deg_to_rad(r));
  switch (q & 3) {
    case 0: return {s, c};
    case 1: return {c, -s};
    case 2: return {-s, -c};
    default: return {-c, s};
  }
}

inline SinCos<double> sincos_deg_poly(double deg) noexcept {
  // The reduction of sincos_deg(), operation for operation.
  const double a = wrap_deg_360(deg);
  if (!std::isfinite(a)) return {a - a, a - a};  // NaN for NaN/Inf
  // (a + 45)/90 is in [0.5, 4.5): the truncation is the floor, without a libm call.
  const int q = static_cast<int>((a + 45.0) / 90.0);
  const double r = a - 90.0 * static_cast<double>(q);
  const double x = deg_to_rad(r);
  const double s = detail::trig_kernel::sin_kernel(x);
  const double c = detail::trig_kernel::cos_kernel(x);
  // The quadrant by selects and exact sign multiplications (q = 4, from a ≥ 315°, acts as 0, as
  // sincos_deg's q & 3 does): sin = ±(s or c), cos = ±(c or s).
  const bool odd = (q & 1) != 0;
  const double sign_sin = (q & 2) != 0 ? -1.0 : 1.0;
  const double sign_cos = ((q + 1) & 2) != 0 ? -1.0 : 1.0;
  return {sign_sin * (odd ? c : s), sign_cos * (odd ? s : c)};
}

}  // namespace balcal
