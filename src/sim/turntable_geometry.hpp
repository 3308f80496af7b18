#pragma once
/// \file turntable_geometry.hpp
/// The true gravity vector of a turntable position (docs/simulator.md, "Turntable"), written once
/// for every lane type: the scalar simulator (simulate.cpp, Lane = double) and the Monte Carlo's
/// session kernels (src/isa/session_impl.hpp, Lane = an xsimd batch of doubles) run this code, so
/// each lane repeats the scalar operations in the same order. The caller supplies the sines and
/// cosines (a `Trig`: the C library's or the polynomials, TrigMethod); the rest is + − × on Lane,
/// Lane(x) broadcasting a double. Plain doubles only (no Eigen or standard-library call: a
/// per-instruction-set unit must not emit an inline function another object could use).

#include <array>
#include <numbers>

#include "balcal/angles.hpp"
#include "balcal/detail/trig_kernel.hpp"

namespace balcal::app {

/// The turntable's constant terms as the geometry uses them (PreparedModel::turntable).
struct TurntableTerms {
  double wobble_harmonic = 0;   ///< SensorModel::wobble_harmonic, as a double
  double wobble_phase_deg = 0;  ///< SensorModel::wobble_phase_deg
  double wobble_deg = 0;        ///< SensorModel::wobble_deg
  double up[3]{0, 0, 1};        ///< up in the frame of the tilted base, unit
};

/// The three factors of Rodrigues' formula for a rotation by θ (radians) about a unit axis u,
/// R = cos θ·I + (sin θ/θ)·[t]× + ((1 − cos θ)/θ²)·t·tᵀ with t = θ·u, as functions of θ².
template <class Lane>
struct TiltFactors {
  Lane cos;                  ///< cos θ
  Lane sin_over_angle;       ///< sin θ/θ (1 at θ = 0)
  Lane versine_over_square;  ///< (1 − cos θ)/θ² (½ at θ = 0)
};

/// The largest θ² polynomial_tilt_factors() covers: θ = π/4.
inline constexpr double polynomial_tilt_max_square =
    0.25 * std::numbers::pi * 0.25 * std::numbers::pi;

/// TiltFactors of θ² = z ≤ polynomial_tilt_max_square by fdlibm's polynomials in z
/// (balcal/detail/trig_kernel.hpp), within an ulp or two, exactly 1, 1 and ½ at z = 0 (no
/// branch, no square root, no division).
template <class Lane>
[[gnu::always_inline]] inline TiltFactors<Lane> polynomial_tilt_factors(const Lane& z) noexcept {
  namespace trig_kernel = balcal::detail::trig_kernel;
  return {trig_kernel::cos_kernel_of_square(z), Lane(1.0) + z * trig_kernel::sin_poly(z),
          Lane(0.5) - trig_kernel::cos_poly(z)};
}

/// The true g in the tool frame, unit, g, at the axis angles reached (degrees; quantised plus
/// positioning errors) with the bearing play (degrees):
///   g = R_z(T_a)·W·R_y(I_a)·u_base,
/// W the toolface axis's tilt by t = (wobble·cos φ + play_x, wobble·sin φ + play_y, 0) radians,
/// φ = harmonic·T_a + phase, by Rodrigues' formula (TiltFactors of θ² = t·t); the rotations
/// applied to the vector right to left (three 3-vector rotations, not two 3×3 matrix products).
/// `trig` supplies trig.sincos_deg(Lane) → SinCos<Lane> and trig.tilt_factors(Lane z) →
/// TiltFactors<Lane>, called in this order: the wobble's angle, the tilt, I_a, T_a.
template <class Lane, class Trig>
[[gnu::always_inline]] inline std::array<Lane, 3> turntable_gravity(
    const TurntableTerms& t, const Lane& axis_inclination_deg, const Lane& axis_toolface_deg,
    const Lane& play_x_deg, const Lane& play_y_deg, Trig&& trig) noexcept {
  const Lane rad_per_deg(std::numbers::pi / 180.0);  // balcal::deg_to_rad's constant
  // Tilt of the toolface axis in the frame of the inclination axis: wobble plus bearing play.
  const SinCos<Lane> w =
      trig.sincos_deg(Lane(t.wobble_harmonic) * axis_toolface_deg + Lane(t.wobble_phase_deg));
  const Lane tx = (Lane(t.wobble_deg) * w.cos + play_x_deg) * rad_per_deg;
  const Lane ty = (Lane(t.wobble_deg) * w.sin + play_y_deg) * rad_per_deg;
  const TiltFactors<Lane> f = trig.tilt_factors(tx * tx + ty * ty);
  // v = R_y(I_a)·u_base.
  const SinCos<Lane> i = trig.sincos_deg(axis_inclination_deg);
  const Lane up_x(t.up[0]);
  const Lane up_y(t.up[1]);
  const Lane up_z(t.up[2]);
  const Lane vx = i.cos * up_x + i.sin * up_z;
  const Lane vy = up_y;
  const Lane vz = i.cos * up_z - i.sin * up_x;
  // v ← W·v = cos θ·v + (sin θ/θ)·(t × v) + ((1 − cos θ)/θ²)·(t·v)·t, t_z = 0.
  const Lane tv = f.versine_over_square * (tx * vx + ty * vy);
  const Lane ux = f.cos * vx + f.sin_over_angle * (ty * vz) + tv * tx;
  const Lane uy = f.cos * vy - f.sin_over_angle * (tx * vz) + tv * ty;
  const Lane uz = f.cos * vz + f.sin_over_angle * (tx * vy - ty * vx);
  // g = R_z(T_a)·v.
  const SinCos<Lane> r = trig.sincos_deg(axis_toolface_deg);
  return {r.cos * ux - r.sin * uy, r.sin * ux + r.cos * uy, uz};
}

}  // namespace balcal::app
