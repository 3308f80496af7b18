#pragma once
/// \file attitude.hpp
/// The gravity vector of an attitude (paper eq. 1) and its inverse: inclination I and gravity
/// toolface T from a corrected accelerometer vector G.
///
/// Conventions (docs/conventions in the README):
///   g(I, T) = [sin I·cos T, sin I·sin T, cos I]   (units of g)
///   I = atan2(hypot(gx, gy), gz) in [0°, 180°],   T = atan2(gy, gx) wrapped to [0°, 360°).

#include <cmath>
#include <limits>

#include "balcal/angles.hpp"
#include "balcal/types.hpp"

namespace balcal {

/// Outcome of solving an attitude from a vector.
enum class AttitudeStatus {
  ok,                  ///< inclination and toolface are both valid
  toolface_undefined,  ///< horizontal component below toolface_threshold(): inclination valid,
                       ///< toolface set to 0 and meaningless (the tool is vertical)
  zero_vector,         ///< |G| = 0: nothing to solve; both angles set to 0 and meaningless
  non_finite_input,    ///< G has a NaN or infinite component; both angles are NaN
};

/// Short, stable text for a status ("ok", "toolface undefined", ...).
[[nodiscard]] constexpr const char* to_string(AttitudeStatus s) noexcept {
  switch (s) {
    case AttitudeStatus::ok: return "ok";
    case AttitudeStatus::toolface_undefined: return "toolface undefined";
    case AttitudeStatus::zero_vector: return "zero vector";
    case AttitudeStatus::non_finite_input: return "non-finite input";
  }
  return "unknown";
}

/// An attitude in degrees, with the status of the solve that produced it.
template <class Scalar>
struct AttitudeDeg {
  Scalar inclination_deg;  ///< I in [0°, 180°]
  Scalar toolface_deg;     ///< T in [0°, 360°); meaningful only when status == ok
  AttitudeStatus status;

  /// True when the inclination is meaningful (ok or toolface_undefined).
  [[nodiscard]] bool inclination_valid() const noexcept {
    return status == AttitudeStatus::ok || status == AttitudeStatus::toolface_undefined;
  }
  /// True when the toolface is meaningful.
  [[nodiscard]] bool toolface_valid() const noexcept { return status == AttitudeStatus::ok; }
};

/// An attitude in radians, with the status of the solve that produced it.
template <class Scalar>
struct AttitudeRad {
  Scalar inclination_rad;  ///< I in [0, π]
  Scalar toolface_rad;     ///< T in [0, 2π); meaningful only when status == ok
  AttitudeStatus status;

  [[nodiscard]] bool inclination_valid() const noexcept {
    return status == AttitudeStatus::ok || status == AttitudeStatus::toolface_undefined;
  }
  [[nodiscard]] bool toolface_valid() const noexcept { return status == AttitudeStatus::ok; }
};

/// Relative horizontal magnitude hypot(gx, gy)/|G| below which the toolface is undefined:
/// 64·ε of the scalar (1.4e-14 in double, i.e. I ≈ 8e-13°; 7.6e-6 in float, I ≈ 4.4e-4°).
/// Below it the rounding of G = C·M alone moves the toolface by more than about 1/64 rad.
template <class Scalar>
[[nodiscard]] constexpr Scalar toolface_threshold() noexcept {
  return Scalar(64) * std::numeric_limits<Scalar>::epsilon();
}

/// Paper eq. (1): the theoretical gravity vector g(I, T), in g, for I and T in degrees.
/// Exact (0 and ±1) at multiples of 90°.
template <class Scalar>
[[nodiscard]] Vector3<Scalar> gravity_vector_deg(Scalar inclination_deg,
                                                 Scalar toolface_deg) noexcept;

/// Paper eq. (1) with I and T in radians.
template <class Scalar>
[[nodiscard]] Vector3<Scalar> gravity_vector_rad(Scalar inclination_rad,
                                                 Scalar toolface_rad) noexcept;

/// Solves I and T, in degrees, from a (corrected) vector G in any unit; only its direction
/// matters. See AttitudeStatus for the cases where an angle is undefined.
template <class Scalar>
[[nodiscard]] AttitudeDeg<Scalar> solve_attitude_deg(const Vector3<Scalar>& G) noexcept;

/// As solve_attitude_deg(), in radians.
template <class Scalar>
[[nodiscard]] AttitudeRad<Scalar> solve_attitude_rad(const Vector3<Scalar>& G) noexcept;

// ---------------------------------------------------------------------------------------------

template <class Scalar>
Vector3<Scalar> gravity_vector_deg(Scalar inclination_deg, Scalar toolface_deg) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return Vector3<Scalar>(i.sin * t.cos, i.sin * t.sin, i.cos);
}

template <class Scalar>
Vector3<Scalar> gravity_vector_rad(Scalar inclination_rad, Scalar toolface_rad) noexcept {
  const Scalar si = std::sin(inclination_rad);
  return Vector3<Scalar>(si * std::cos(toolface_rad), si * std::sin(toolface_rad),
                         std::cos(inclination_rad));
}

namespace detail {

/// I in [0, π] and T straight from atan2, in (−π, π], with the status.
template <class Scalar>
[[nodiscard]] AttitudeRad<Scalar> solve_attitude_unwrapped(const Vector3<Scalar>& G) noexcept {
  constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  if (!G.allFinite()) return {nan, nan, AttitudeStatus::non_finite_input};
  const Scalar h = std::hypot(G.x(), G.y());
  const Scalar norm = std::hypot(h, G.z());
  if (norm == Scalar(0)) return {Scalar(0), Scalar(0), AttitudeStatus::zero_vector};
  const Scalar inclination = std::atan2(h, G.z());
  if (h <= toolface_threshold<Scalar>() * norm) {
    return {inclination, Scalar(0), AttitudeStatus::toolface_undefined};
  }
  return {inclination, std::atan2(G.y(), G.x()), AttitudeStatus::ok};
}

}  // namespace detail

template <class Scalar>
AttitudeRad<Scalar> solve_attitude_rad(const Vector3<Scalar>& G) noexcept {
  constexpr Scalar two_pi = Scalar(2) * std::numbers::pi_v<Scalar>;
  AttitudeRad<Scalar> a = detail::solve_attitude_unwrapped(G);
  if (a.toolface_rad < Scalar(0)) a.toolface_rad += two_pi;
  if (a.toolface_rad >= two_pi) a.toolface_rad = Scalar(0);  // −tiny + 2π rounds to 2π
  return a;
}

template <class Scalar>
AttitudeDeg<Scalar> solve_attitude_deg(const Vector3<Scalar>& G) noexcept {
  const AttitudeRad<Scalar> a = detail::solve_attitude_unwrapped(G);
  // Shift by 360 after converting atan2's (−180°, 180°]: more accurate than converting [0, 2π).
  Scalar toolface_deg = rad_to_deg(a.toolface_rad);
  if (toolface_deg < Scalar(0)) toolface_deg += Scalar(360);
  if (toolface_deg >= Scalar(360)) toolface_deg = Scalar(0);
  return {rad_to_deg(a.inclination_rad), toolface_deg, a.status};
}

}  // namespace balcal
