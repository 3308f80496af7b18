#pragma once
/// \file core_test_support.hpp
/// Shared helpers of the core tests: per-scalar tolerances, a deterministic simulated affine
/// sensor M = K·g + b (the library's AffineSensorModel), readings of a design's positions, and the
/// worst attitude errors of a correction over a toolface sweep. No heap: usable inside the
/// no-malloc test.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include "balcal/balcal.hpp"

namespace balcal_test {

using balcal::Matrix3;
using balcal::Vector3;

/// Per-scalar tolerances, degrees unless stated. The double values are the brief's; the float ones
/// are measured worst cases (quoted) with a margin of 2.5–10×.
template <class Scalar>
struct Tol;

template <>
struct Tol<double> {
  /// g → solve round trip, I and T. Measured 2.8e-14°.
  static constexpr double round_trip_deg = 1e-12;
  /// Ideal sensor (M = g): every method, every toolface, every inclination. Measured 8.5e-14°.
  static constexpr double ideal_deg = 1e-12;
  /// Affine sensor at the calibration inclination: balance methods and LS. Measured 1.7e-13°.
  static constexpr double affine_deg = 1e-9;
  /// Relative tolerance of areas and closed-form constants computed through sincos_deg.
  static constexpr double relative = 1e-12;
  /// Relative tolerance of a determinant of three nearly parallel unit columns (|det| down to
  /// 1.5e-5, so cancellation could cost digits). Measured 8.9e-16.
  static constexpr double det_relative = 1e-12;
  /// Relative tolerance of the statistics of a short series.
  static constexpr double stats = 1e-13;
};

template <>
struct Tol<float> {
  /// Measured 1.5e-5° (I near 180°: one ulp of 180 in float) and 7.6e-6° (T).
  static constexpr float round_trip_deg = 6e-5f;
  /// Measured 4.6e-5° (ideal, all methods, I from 0.612° to 150°) and 6.1e-5° (affine at Ic, all
  /// balance methods and LS, 3 seeds, g and volts). Both are one to two ulps of a toolface near
  /// 360° in float (3.05e-5°): the float solve itself, not the correction, sets the floor. The
  /// bound is 5 ulps(360).
  static constexpr float ideal_deg = 1.5e-4f;
  static constexpr float affine_deg = 1.5e-4f;
  static constexpr float relative = 2e-5f;
  /// Measured 3.2e-7 (the cofactor expansion of these matrices loses almost nothing).
  static constexpr float det_relative = 1e-5f;
  static constexpr float stats = 1e-5f;
};

/// One unit in the last place of 360 (3.05e-5 in float, 5.7e-14 in double): the resolution of a
/// toolface in degrees near 360°.
template <class Scalar>
[[nodiscard]] inline Scalar ulp_of_360() noexcept {
  return std::nextafter(Scalar(360), Scalar(720)) - Scalar(360);
}

/// Deterministic uniform numbers in [−1, 1) (splitmix64), the same on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed) noexcept : state_(seed) {}
  double uniform() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;  // 53 bits, [−1, 1)
  }

 private:
  std::uint64_t state_;
};

/// A simulated affine sensor: the library's AffineSensorModel, M = K·g + b (sensor.hpp), held in
/// double and read in any test scalar: g is cast to double, M computed in double, then cast to
/// Scalar, so that the float tests read the same sensor as the double ones, rounded once.
struct AffineSensor {
  balcal::AffineSensorModel<double> model;

  template <class Scalar>
  [[nodiscard]] Vector3<Scalar> reading(const Vector3<Scalar>& g) const noexcept {
    return model.reading(g.template cast<double>()).template cast<Scalar>();
  }
  template <class Scalar>
  [[nodiscard]] Vector3<Scalar> reading_deg(Scalar inclination_deg,
                                            Scalar toolface_deg) const noexcept {
    return reading<Scalar>(balcal::gravity_vector_deg(inclination_deg, toolface_deg));
  }
};

/// The ideal sensor M = g.
inline AffineSensor ideal_sensor() noexcept { return {}; }

/// K = scale·(I + 0.02·U(−1, 1) per entry) (scale factor and misalignment errors of up to 2%)
/// and b = scale·(up to 1 mg per axis), from a fixed seed: `scale` is the output scale (1 for g,
/// 5 for a 5 V/g analogue output).
inline AffineSensor random_affine_sensor(std::uint64_t seed, double scale) noexcept {
  Random r(seed);
  AffineSensor s;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      s.model.K(i, j) = scale * ((i == j ? 1.0 : 0.0) + 0.02 * r.uniform());
  }
  for (int i = 0; i < 3; ++i) s.model.b(i) = scale * (1e-3 * r.uniform());
  return s;
}

/// An affine sensor whose K and b are quadratic in temperature about 25 °C:
/// K(t) = K₀ + K₁·Δ + K₂·Δ², b(t) = b₀ + b₁·Δ + b₂·Δ², Δ = t − 25 °C, in the sensor's raw units
/// (K₀, b₀: at_reference). At each temperature it is the AffineSensor at(t). Its coefficients are
/// large (tens of ppm/°C, µg/°C²) so that the interpolation error between calibration
/// temperatures is far above rounding, in float too.
struct ThermalSensor {
  AffineSensor at_reference;
  Eigen::Matrix3d K1 = Eigen::Matrix3d::Zero();  ///< per °C
  Eigen::Matrix3d K2 = Eigen::Matrix3d::Zero();  ///< per °C²
  Eigen::Vector3d b1 = Eigen::Vector3d::Zero();  ///< per °C
  Eigen::Vector3d b2 = Eigen::Vector3d::Zero();  ///< per °C²

  [[nodiscard]] AffineSensor at(double temperature_c) const noexcept {
    const double d = temperature_c - 25.0;
    AffineSensor s = at_reference;
    s.model.K += K1 * d + K2 * d * d;
    s.model.b += b1 * d + b2 * d * d;
    return s;
  }
};

/// The ThermalSensor of the temperature tests: random_affine_sensor(seed, scale) at 25 °C, scale
/// factors −150…+150 ppm/°C and misalignment drift up to 20 ppm/°C (K₁), ±1 ppm/°C² (K₂), bias
/// ±50 µg/°C (b₁) and ±0.5 µg/°C² (b₂), all times `scale`, from the same seed.
inline ThermalSensor random_thermal_sensor(std::uint64_t seed, double scale) noexcept {
  ThermalSensor s;
  s.at_reference = random_affine_sensor(seed, scale);
  Random r(seed + 1000);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      s.K1(i, j) = scale * ((i == j ? 150e-6 : 20e-6) * r.uniform());
      s.K2(i, j) = scale * ((i == j ? 1e-6 : 0.1e-6) * r.uniform());
    }
    s.b1(i) = scale * (50e-6 * r.uniform());
    s.b2(i) = scale * (0.5e-6 * r.uniform());
  }
  return s;
}

/// Readings of every position of a design, fixed storage.
template <class Scalar>
struct DesignReadings {
  std::array<Vector3<Scalar>, balcal::max_design_positions> values{};
  int count = 0;
  [[nodiscard]] std::span<const Vector3<Scalar>> span() const noexcept {
    return {values.data(), static_cast<std::size_t>(count)};
  }
};

template <class Scalar>
[[nodiscard]] DesignReadings<Scalar> readings_of(const balcal::Design<Scalar>& d,
                                                 const AffineSensor& sensor) noexcept {
  DesignReadings<Scalar> r;
  r.count = d.position_count;
  for (int i = 0; i < d.position_count; ++i) {
    r.values[i] = sensor.reading_deg(d.positions[i].inclination_deg, d.positions[i].toolface_deg);
  }
  return r;
}

/// Worst errors of a correction over the toolface sweep 0°, 5°, …, 360° (73 points, both ends)
/// at one inclination.
template <class Scalar>
struct SweepErrors {
  Scalar max_abs_di_deg = 0;
  Scalar max_abs_dt_deg = 0;
  int points = 0;
  int not_ok = 0;  ///< points whose solve status is not ok
};

template <class Scalar>
[[nodiscard]] SweepErrors<Scalar> sweep_errors(const balcal::Correction<Scalar>& c,
                                               const AffineSensor& sensor,
                                               Scalar inclination_deg) noexcept {
  SweepErrors<Scalar> e;
  for (int k = 0; k <= 72; ++k) {
    const Scalar t = Scalar(5) * static_cast<Scalar>(k);
    const Vector3<Scalar> m = sensor.reading_deg(inclination_deg, t);
    const balcal::AttitudeDeg<Scalar> a = balcal::solve_attitude_deg<Scalar>(c.apply(m));
    ++e.points;
    if (a.status != balcal::AttitudeStatus::ok) {
      ++e.not_ok;
      continue;
    }
    e.max_abs_di_deg = std::max(e.max_abs_di_deg, std::abs(a.inclination_deg - inclination_deg));
    e.max_abs_dt_deg =
        std::max(e.max_abs_dt_deg, std::abs(balcal::toolface_error_deg(a.toolface_deg, t)));
  }
  return e;
}

/// max |a − b| over the entries.
template <class Derived1, class Derived2>
[[nodiscard]] auto max_abs_diff(const Eigen::MatrixBase<Derived1>& a,
                                const Eigen::MatrixBase<Derived2>& b) noexcept {
  return (a - b).cwiseAbs().maxCoeff();
}

}  // namespace balcal_test
