#pragma once
/// \file detail/condition_number.hpp
/// The 2-norm condition number σ_max/σ_min of a 3×3 matrix that calibrate() checks every reading
/// matrix with (internals of correction.hpp): a closed form in double (two largest eigenvalues of
/// Gram matrices, the inverse by partial pivoting) where it is accurate to 1e-9 relative, else
/// the Jacobi SVD. No heap, no exceptions.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include <Eigen/Dense>

#include "balcal/types.hpp"

namespace balcal::detail {

/// Condition number σ_max/σ_min of a 3×3 matrix by the Jacobi SVD (infinity when singular).
template <class Scalar>
[[nodiscard]] Scalar condition_number_svd(const Matrix3<Scalar>& m) noexcept {
  const Eigen::JacobiSVD<Matrix3<Scalar>> svd(m);
  const Vector3<Scalar> s = svd.singularValues();
  if (!(s(2) > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
  return s(0) / s(2);
}

/// Largest condition number condition_number_closed_form() answers; above it, the SVD.
inline constexpr double closed_form_max_condition = 1e5;
/// Largest estimated relative error of each of the two eigenvalues it computes.
inline constexpr double closed_form_eigen_tolerance = 1e-10;

/// The largest eigenvalue of the symmetric 3×3 matrix [[b00 b01 b02] [b01 b11 b12] [b02 b12 b22]]
/// (positive semi-definite here) by the trigonometric closed form (Smith 1961), or NaN when its
/// rounding error could exceed closed_form_eigen_tolerance relative.
///
/// λ₁ = q + 2p·cos(acos(r)/3), q = tr B/3, p = ‖B − qI‖_F/√6, r = det((B − qI)/p)/2. Every step
/// but the formula for r is a backward-stable function of B (Weyl: an eigenvalue moves by at most
/// ‖δB‖₂, i.e. a few ε·λ₁). The error δr ≲ 50ε committed in r is not; through the acos it moves
/// λ₁ by 2p·sin φ·δr/(3·sin 3φ) = 2p·δr/(3·(4cos²φ − 1)), φ = acos(r)/3: at most 2p·δr/9 when
/// λ₂ ≈ λ₃ (r → 1), unbounded when λ₁ ≈ λ₂ (r → −1: the half-precision loss of the closed form
/// at a double eigenvalue). Declined when that bound exceeds the tolerance.
[[nodiscard]] inline double symmetric3_largest_eigenvalue(double b00, double b11, double b22,
                                                          double b01, double b02,
                                                          double b12) noexcept {
  const double q = (b00 + b11 + b22) / 3;
  const double off = b01 * b01 + b02 * b02 + b12 * b12;
  const double d0 = b00 - q;
  const double d1 = b11 - q;
  const double d2 = b22 - q;
  const double p2 = (d0 * d0 + d1 * d1 + d2 * d2 + 2 * off) / 6;
  if (!(p2 > 0)) return q;  // B = qI
  const double p = std::sqrt(p2);
  const double det =
      d0 * (d1 * d2 - b12 * b12) - b01 * (b01 * d2 - b12 * b02) + b02 * (b01 * b12 - d1 * b02);
  const double r = std::clamp(det / (2 * p2 * p), -1.0, 1.0);
  const double c = std::cos(std::acos(r) / 3);  // cos φ in [½, 1]
  const double lambda = q + 2 * p * c;
  // dλ₁/dr = 2p·sin φ/(3·sin 3φ) = 2p/(3·(4cos²φ − 1)): 2p/9 at r = 1, unbounded at r = −1.
  constexpr double r_error = 50 * std::numeric_limits<double>::epsilon();
  if (!(2 * p * r_error <= closed_form_eigen_tolerance * lambda * 3 * (4 * c * c - 1)))
    return std::numeric_limits<double>::quiet_NaN();
  return lambda;
}

/// The inverse of a 3×3 matrix by Gaussian elimination with partial pivoting: backward stable,
/// each column the exact solution for a matrix within a few ε·‖a‖ of a, so ‖δa⁻¹‖/‖a⁻¹‖ ≲
/// c·ε·cond(a). (The cofactor formula adj a/det a is not: its triple product det a errs by
/// ε·σ₁³, i.e. ε·cond² relative when σ₂ and σ₃ are both small.) false when a pivot is 0.
[[nodiscard]] inline bool inverse_partial_pivoting(const Eigen::Matrix3d& a,
                                                   Eigen::Matrix3d& inverse) noexcept {
  // [a | I] reduced to [U | L⁻¹P], row by row.
  std::array<std::array<double, 6>, 3> m{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[i][j] = a(i, j);
    m[i][3 + i] = 1;
  }
  for (int k = 0; k < 3; ++k) {
    int pivot = k;
    for (int i = k + 1; i < 3; ++i) {
      if (std::abs(m[i][k]) > std::abs(m[pivot][k])) pivot = i;
    }
    if (!(m[pivot][k] != 0)) return false;
    std::swap(m[k], m[pivot]);
    for (int i = k + 1; i < 3; ++i) {
      const double f = m[i][k] / m[k][k];
      for (int j = k; j < 6; ++j) m[i][j] -= f * m[k][j];
    }
  }
  for (int c = 0; c < 3; ++c) {  // back substitution, column c of the inverse
    for (int i = 2; i >= 0; --i) {
      double x = m[i][3 + c];
      for (int j = i + 1; j < 3; ++j) x -= m[i][j] * inverse(j, c);
      inverse(i, c) = x / m[i][i];
    }
  }
  return true;
}

/// Condition number σ_max/σ_min of a 3×3 matrix without an SVD, in double whatever the scalar;
/// NaN when it declines (the caller then takes the SVD): when m is zero, not finite or badly
/// scaled beyond 2^±1000, singular, when the estimate exceeds closed_form_max_condition, or when
/// the top two eigenvalues below are too close for the closed form.
///
/// cond = σ_max(m)·σ_max(m⁻¹) = √(λ_max(mᵀm)·λ_max(m⁻ᵀm⁻¹)): two largest eigenvalues, each
/// accurate to a few ε relative (Weyl; symmetric3_largest_eigenvalue), and m⁻¹ by partial
/// pivoting, whose relative error is c·ε·cond (inverse_partial_pivoting). σ_min from the
/// smallest eigenvalue of mᵀm would lose relative accuracy like ε·cond² instead. Measured against
/// the SVD on 3·10⁵ matrices of prescribed spectra (1, σ₂, σ₃ ≥ 1e-5): at most 1.4ε·cond, and up
/// to 2e-10 where two eigenvalues nearly coincide (the closed form's own tolerance, 1e-10 each).
/// At the bound 1e5 that is ≲ 3e-11 + 2e-10: within 1e-9 with a margin of 4, where the Jacobi
/// SVD itself is exact to ~ε·cond (its σ_min errs by ~ε·σ_max). tests/test_correction.cpp
/// asserts 1e-9 on random, near-singular, clustered and scaled matrices.
/// Above 1e5 — the float default limit is 8.4e4; double's 4.5e13 matters only to reject — the
/// SVD answers. m is scaled by a power of two first (exact), so readings of any magnitude
/// neither overflow nor underflow.
template <class Scalar>
[[nodiscard]] double condition_number_closed_form(const Matrix3<Scalar>& m) noexcept {
  constexpr double declined = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Matrix3d d = m.template cast<double>();
  const double largest = d.cwiseAbs().maxCoeff();
  if (!(largest > 0) || !(largest <= std::numeric_limits<double>::max())) return declined;
  int exponent = 0;
  (void)std::frexp(largest, &exponent);
  if (exponent < -1000 || exponent > 1000) return declined;
  const Eigen::Matrix3d a = d * std::ldexp(1.0, -exponent);  // exact: largest |a_ij| in [½, 1)
  Eigen::Matrix3d x;
  if (!inverse_partial_pivoting(a, x)) return declined;
  const auto top_of_gram = [](const Eigen::Matrix3d& g) {
    const Eigen::Vector3d c0 = g.col(0);
    const Eigen::Vector3d c1 = g.col(1);
    const Eigen::Vector3d c2 = g.col(2);
    return symmetric3_largest_eigenvalue(c0.dot(c0), c1.dot(c1), c2.dot(c2), c0.dot(c1), c0.dot(c2),
                                         c1.dot(c2));
  };
  const double cond = std::sqrt(top_of_gram(a) * top_of_gram(x));
  if (!(cond <= closed_form_max_condition)) return declined;  // NaN included
  return std::max(cond, 1.0);
}

#ifdef BALCAL_FLOAT_ONLY
/// BALCAL_FLOAT_ONLY defined: a target whose FPU has single precision alone (a Cortex-M4F,
/// docs/firmware.md), where double arithmetic is software-emulated; float computes in float.
inline constexpr bool float_only = true;
#else
inline constexpr bool float_only = false;
#endif

/// Condition number σ_max/σ_min of a 3×3 matrix (infinity when singular):
/// condition_number_closed_form() where it answers (within 1e-9 of the SVD's), else the SVD.
/// With float_only, float takes its own SVD alone (no double compiled in); the figure then has
/// float's rounding, ~ε·cond relative.
template <class Scalar>
[[nodiscard]] Scalar condition_number(const Matrix3<Scalar>& m) noexcept {
  if constexpr (float_only && std::is_same_v<Scalar, float>) {
    return condition_number_svd(m);
  } else {
    const double fast = condition_number_closed_form(m);
    if (!std::isnan(fast)) return static_cast<Scalar>(fast);
    return condition_number_svd(m);
  }
}

}  // namespace balcal::detail
