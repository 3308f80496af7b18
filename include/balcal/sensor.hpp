#pragma once
/// \file sensor.hpp
/// The sensor model of a triaxial accelerometer: what a reading M is for a gravity vector g.
///
/// - AccelerometerModel: misaligned sensitive axes, scale-factor errors, biases and the
///   second-order terms (docs/simulator.md, "Sensor"); its reading (accelerometer_reading(), for
///   any lane type) is what the simulator's scalar and SIMD code read their volts from.
/// - AffineSensorModel: M = K·g + b, its affine part (AccelerometerModel::affine()); what the
///   first-order error model (error_model.hpp) and the balance argument (docs/methods.md) need.
///
/// Units: g in g (a unit vector for gravity at rest), readings in the raw unit of the sensor
/// (volts at `sensitivity` V/g for the paper's analogue output, counts, or g).

#include <array>
#include <cstddef>

#include "balcal/attitude.hpp"
#include "balcal/types.hpp"

namespace balcal {

/// An affine sensor M = K·g + b: K scale/misalignment (raw units per g), b bias (raw units).
/// The balance argument (docs/methods.md) makes every balance design exact at its Ic for it.
template <class Scalar>
struct AffineSensorModel {
  Matrix3<Scalar> K = Matrix3<Scalar>::Identity();
  Vector3<Scalar> b = Vector3<Scalar>::Zero();

  /// The reading of gravity vector g (in g).
  [[nodiscard]] Vector3<Scalar> reading(const Vector3<Scalar>& g) const noexcept {
    return K * g + b;
  }
  /// The reading at attitude (I, T), degrees (paper eq. 1).
  [[nodiscard]] Vector3<Scalar> reading_deg(Scalar inclination_deg,
                                            Scalar toolface_deg) const noexcept {
    return reading(gravity_vector_deg(inclination_deg, toolface_deg));
  }
};

/// The unit sensitive axes of a misaligned triad as the rows of A:
///   A_i = normalise(e_i + 10⁻³·Σ_{j≠i} m_ij·e_j),
/// m_ij = misalignment_mrad(i, j) the tilt of sensitive axis i towards case axis j, mrad (the
/// diagonal is ignored). The axes are not orthogonal.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> misaligned_axes(const Matrix3<Scalar>& misalignment_mrad) noexcept {
  Matrix3<Scalar> axes;
  for (int i = 0; i < 3; ++i) {
    Vector3<Scalar> row = Vector3<Scalar>::Unit(i);
    for (int j = 0; j < 3; ++j) {
      if (j != i) row(j) += Scalar(1e-3) * misalignment_mrad(i, j);
    }
    axes.row(i) = row.normalized().transpose();
  }
  return axes;
}

/// AccelerometerModel's terms as its reading multiplies by them (AccelerometerModel::terms()),
/// plain arrays: what a vectorised simulation broadcasts into its lanes (no Eigen call there).
template <class Scalar>
struct AccelerometerTerms {
  Scalar axes[3][3]{};                  ///< A, [row][column]
  Scalar scale[3]{};                    ///< 1 + 10⁻⁶·s_i
  Scalar bias_g[3]{};                   ///< 10⁻³·b_i, g
  Scalar quadratic_ug_per_g2[3]{};      ///< q_i, µg/g²
  Scalar cross_axis_ug_per_g2[3][3]{};  ///< c_ij, µg/g² (diagonal 0, unused)
  Scalar sensitivity = 1;               ///< raw units per g
};

/// The reading M of gravity vector g (in g, tool frame), raw units, AccelerometerModel's formula
/// below, lane by lane: Lane is Scalar, or a SIMD batch of Scalar (Lane(x) broadcasts; + and ×
/// lane by lane). The operations and their order are fixed, not left to Eigen's product (whose
/// summation order depends on its version and the SIMD flags): rows 0 and 1 of A·g summed left
/// to right, row 2 as p0 + (p1 + p2), then the terms left to right, so that every lane type
/// gives the same bits (src/sim/session_kernels.hpp).
template <class Lane, class Scalar>
[[nodiscard]] std::array<Lane, 3> accelerometer_reading(const AccelerometerTerms<Scalar>& t,
                                                        const std::array<Lane, 3>& g) noexcept {
  const auto product = [&](int i, int j) {
    return Lane(t.axes[i][j]) * g[static_cast<std::size_t>(j)];
  };
  const std::array<Lane, 3> a{(product(0, 0) + product(0, 1)) + product(0, 2),
                              (product(1, 0) + product(1, 1)) + product(1, 2),
                              product(2, 0) + (product(2, 1) + product(2, 2))};
  std::array<Lane, 3> m;
  for (std::size_t i = 0; i < 3; ++i) {
    Lane cross(Scalar(0));
    for (std::size_t j = 0; j < 3; ++j) {
      if (j != i) cross = cross + Lane(t.cross_axis_ug_per_g2[i][j]) * a[i] * a[j];
    }
    const Lane f = Lane(t.scale[i]) * a[i] + Lane(t.bias_g[i]) +
                   Lane(Scalar(1e-6)) * (Lane(t.quadratic_ug_per_g2[i]) * a[i] * a[i] + cross);
    m[i] = Lane(t.sensitivity) * f;
  }
  return m;
}

/// A triaxial accelerometer with second-order terms. With a = A·g the specific force along each
/// sensitive axis (g), axis i reads
///   M_i = sensitivity·[(1 + 10⁻⁶·s_i)·a_i + 10⁻³·b_i + 10⁻⁶·(q_i·a_i² + Σ_{j≠i} c_ij·a_i·a_j)]
/// (s_i ppm, b_i mg, q_i and c_ij µg/g²), noise-free and unrounded.
template <class Scalar>
struct AccelerometerModel {
  /// Nominal sensitivity, raw units per g (5 V/g: the paper's analogue output).
  Scalar sensitivity = 1;
  /// A: the unit sensitive axes as rows, in the tool (case) frame (misaligned_axes()).
  Matrix3<Scalar> axes = Matrix3<Scalar>::Identity();
  /// Scale-factor error s_i of each axis, ppm of the sensitivity.
  Vector3<Scalar> scale_error_ppm = Vector3<Scalar>::Zero();
  /// Bias b_i of each axis, mg (1 mg = 10⁻³ g).
  Vector3<Scalar> bias_mg = Vector3<Scalar>::Zero();
  /// Quadratic nonlinearity q_i (K2) of each axis, µg/g².
  Vector3<Scalar> quadratic_ug_per_g2 = Vector3<Scalar>::Zero();
  /// Cross-axis nonlinearity: (i, j) is c_ij, the coefficient of a_i·a_j in axis i, µg/g²
  /// (the diagonal is unused and 0).
  Matrix3<Scalar> cross_axis_ug_per_g2 = Matrix3<Scalar>::Zero();

  /// The reading of gravity vector g (in g, tool frame), raw units: accelerometer_reading() of
  /// terms().
  [[nodiscard]] Vector3<Scalar> reading(const Vector3<Scalar>& g) const noexcept {
    const std::array<Scalar, 3> m =
        accelerometer_reading(terms(), std::array<Scalar, 3>{g(0), g(1), g(2)});
    return {m[0], m[1], m[2]};
  }

  /// The terms as the reading multiplies by them: A, 1 + 10⁻⁶·s_i, 10⁻³·b_i, q_i, c_ij and the
  /// sensitivity, each by the one operation above.
  [[nodiscard]] AccelerometerTerms<Scalar> terms() const noexcept {
    AccelerometerTerms<Scalar> t;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        t.axes[i][j] = axes(i, j);
        t.cross_axis_ug_per_g2[i][j] = cross_axis_ug_per_g2(i, j);
      }
      t.scale[i] = 1 + Scalar(1e-6) * scale_error_ppm(i);
      t.bias_g[i] = Scalar(1e-3) * bias_mg(i);
      t.quadratic_ug_per_g2[i] = quadratic_ug_per_g2(i);
    }
    t.sensitivity = sensitivity;
    return t;
  }

  /// The reading at attitude (I, T), degrees (paper eq. 1).
  [[nodiscard]] Vector3<Scalar> reading_deg(Scalar inclination_deg,
                                            Scalar toolface_deg) const noexcept {
    return reading(gravity_vector_deg(inclination_deg, toolface_deg));
  }

  /// The affine part, the second-order terms left out:
  ///   K = sensitivity·diag(1 + 10⁻⁶·s)·A,   b = sensitivity·10⁻³·b_mg.
  [[nodiscard]] AffineSensorModel<Scalar> affine() const noexcept {
    AffineSensorModel<Scalar> s;
    Vector3<Scalar> scale;
    for (int i = 0; i < 3; ++i) {
      scale(i) = 1 + Scalar(1e-6) * scale_error_ppm(i);
      s.b(i) = sensitivity * Scalar(1e-3) * bias_mg(i);
    }
    s.K = sensitivity * scale.asDiagonal() * axes;
    return s;
  }
};

}  // namespace balcal
