#pragma once
/// \file types.hpp
/// Fixed-size Eigen aliases used throughout balcal, templated on the scalar.

#include <Eigen/Core>

namespace balcal {

/// A 3-vector: a gravity vector in g, or a raw accelerometer reading in any consistent unit.
template <class Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

/// A 3×3 matrix: a correction matrix C, or a matrix of three column vectors (W, S).
template <class Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

}  // namespace balcal
