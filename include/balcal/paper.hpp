#pragma once
/// \file paper.hpp
/// The paper's closed-form error model, transcribed as printed, for comparison with the exact
/// model of error_model.hpp (docs/error-model.md explains where they part):
///
///   Cheng W., Hu S., Zhang Y., Chen X., Li G., "Equiangular interval balance correction of
///   correction matrix error for rotary steering drilling tool under near-vertical position",
///   sections 1–2, eqs. (4)–(29).
///
/// Nothing here is used by the rest of balcal. Conventions are the paper's: an ideal
/// accelerometer (readings in g, S ≈ W, C ≈ I), reading errors dS in g, attitude errors in radians,
/// I, T and Ic in degrees (balcal's convention for angles in). Where the printed text is
/// internally inconsistent the function follows the print and its comment says so.
///
/// What the closed forms leave out, in short (tests/test_paper.cpp asserts each with numbers):
///   - eq. (4) writes dC = W·d(adj S)/|S|; the exact d(S⁻¹) = −S⁻¹·dS·S⁻¹ also varies the
///     determinant, dC = (W·d(adj S) − C·d|S|)/|S|. That extra term only rescales G, so it leaves
///     I and T unchanged when they are solved by atan2 — but not through eq. (6);
///   - eqs. (14)–(16) and (26)–(29) are W·d(adj S) *without* the 1/|S| of eq. (4): their
///     coefficients 2·sin²Ic and 0.13397·sin²Ic are |S_ABC|/cos Ic and |S_EABC|/cos Ic, and the
///     14.9× of §2.3 is the ratio of the two determinants, 2/(1 − cos 30°) = 14.93;
///   - eq. (6) holds only for dG ⟂ G (it uses |G| = 1 to eliminate a component) and divides by
///     sin T or cos T.

#include <cmath>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "balcal/types.hpp"

namespace balcal::paper {

// --- Constants of section 2.2 (a₀ = 30°, eqs. 21–26) ---------------------------------------------

/// The equiangular interval a₀ of EABC, degrees (§2.1: 12 positions T_n = (n + 0.5)·a₀).
inline constexpr double interval_deg = 30.0;

/// k₁ = cos(2.5·a₀) = cos 75° (after eq. 21; printed 0.25882).
inline constexpr double k1 = 0.25881904510252076;
/// k₂ = cos(1.5·a₀) − cos(2.5·a₀) = cos 45° − cos 75° (after eq. 24; printed 0.44829).
inline constexpr double k2 = 0.44828773608402676;
/// k₃ = cos(1.5·a₀) = cos 45° (after eq. 24; printed 0.70710).
inline constexpr double k3 = 0.70710678118654752;
/// k₄ = cos(0.5·a₀) = cos 15° (after eq. 24; printed 0.96593).
inline constexpr double k4 = 0.96592582628906829;
/// k₅ = 1 − cos(a₀) = 1 − cos 30° (after eq. 26; printed 0.13397): twice the area of the
/// quadrant triangle (15°, 45°, 75°) on the unit circle; the ABC triangle's is 2.
inline constexpr double k5 = 0.13397459621556135;
/// k₆ = cos(2·a₀) = cos 60° (after eq. 26; printed 0.50000).
inline constexpr double k6 = 0.5;
/// k₇ = cos(a₀) = cos 30° (after eq. 26; printed 0.86603).
inline constexpr double k7 = 0.86602540378443865;

/// The constants as printed, five decimals.
inline constexpr double k1_printed = 0.25882;
inline constexpr double k2_printed = 0.44829;
inline constexpr double k3_printed = 0.70710;
inline constexpr double k4_printed = 0.96593;
inline constexpr double k5_printed = 0.13397;
inline constexpr double k6_printed = 0.50000;
inline constexpr double k7_printed = 0.86603;

/// §2.3 after eq. (29): "the coefficient of the toolface error can in theory be reduced 14.9
/// times" — EABC's 0.13397·sin²Ic against ABC's 2·sin²Ic.
inline constexpr double claimed_improvement = 14.9;
/// The unrounded ratio of the two coefficients, 2/k₅ = 14.928.
inline constexpr double coefficient_ratio = 2.0 / k5;

/// ABC's toolface coefficient 2·sin²Ic (eqs. 14–16), dimensionless.
template <class Scalar>
[[nodiscard]] Scalar abc_toolface_coefficient(Scalar ic_deg) noexcept {
  const Scalar s = sincos_deg(ic_deg).sin;
  return Scalar(2) * s * s;
}

/// EABC's toolface coefficient 0.13397·sin²Ic = k₅·sin²Ic (eqs. 27–29), dimensionless.
template <class Scalar>
[[nodiscard]] Scalar eabc_toolface_coefficient(Scalar ic_deg) noexcept {
  const Scalar s = sincos_deg(ic_deg).sin;
  return Scalar(k5) * s * s;
}

// --- The reading-error patterns the paper assumes
// -------------------------------------------------

/// §1.2 before eq. (7), TC: dS_x1 = dS_y2 = dS_z3 = dS_r (the readings at full scale),
/// every other entry dS_0 (the readings near zero). Column j is the error of position j.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq7_tc_reading_errors(Scalar ds_r, Scalar ds_0) noexcept {
  Matrix3<Scalar> d = Matrix3<Scalar>::Constant(ds_0);
  d.diagonal().setConstant(ds_r);
  return d;
}

/// Eq. (13), ABC: every x and y entry dS_m, every z entry dS_z.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq13_abc_reading_errors(Scalar ds_z, Scalar ds_m) noexcept {
  Matrix3<Scalar> d;
  d.row(0).setConstant(ds_m);
  d.row(1).setConstant(ds_m);
  d.row(2).setConstant(ds_z);
  return d;
}

/// Eqs. (18)–(19), EABC quadrant A (T = 15°, 45°, 75°): dS_x1 = dS_y3 = dS_a,
/// dS_x3 = dS_y1 = dS_b, dS_x2 = dS_y2 = dS_m, every z entry dS_z.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq19_eabc_reading_errors(Scalar ds_a, Scalar ds_b, Scalar ds_m,
                                                       Scalar ds_z) noexcept {
  Matrix3<Scalar> d;
  d << ds_a, ds_m, ds_b,  //
      ds_b, ds_m, ds_a,   //
      ds_z, ds_z, ds_z;
  return d;
}

/// The theoretical matrix W of three positions at Ic (eqs. 9 and 20), columns g(Ic, T_k).
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq20_theoretical_matrix(Scalar ic_deg, Scalar t1_deg, Scalar t2_deg,
                                                      Scalar t3_deg) noexcept {
  Matrix3<Scalar> w;
  w.col(0) = gravity_vector_deg(ic_deg, t1_deg);
  w.col(1) = gravity_vector_deg(ic_deg, t2_deg);
  w.col(2) = gravity_vector_deg(ic_deg, t3_deg);
  return w;
}

// --- Eq. (4)–(6): the general model
// ----------------------------------------------------------------

/// The differential of the adjugate, dS* in eqs. (4), (7) and (21)–(24): adj S is quadratic in
/// S, with columns r₁×r₂, r₂×r₀, r₀×r₁ of the rows r_i of S, so d(adj S) has columns
/// dr₁×r₂ + r₁×dr₂, … — exact and linear in dS (the paper writes each entry out, e.g. eq. 7).
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> adjugate_differential(const Matrix3<Scalar>& S,
                                                    const Matrix3<Scalar>& dS) noexcept {
  Matrix3<Scalar> d;
  for (int i = 0; i < 3; ++i) {
    const int a = (i + 1) % 3;
    const int b = (i + 2) % 3;
    const Vector3<Scalar> ra = S.row(a).transpose(), rb = S.row(b).transpose();
    const Vector3<Scalar> da = dS.row(a).transpose(), db = dS.row(b).transpose();
    d.col(i) = da.cross(rb) + ra.cross(db);
  }
  return d;
}

/// Eq. (4): dC = W·dS*/|S| — the paper's correction-matrix error, without the variation of |S|.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq4_matrix_error(const Matrix3<Scalar>& W, const Matrix3<Scalar>& S,
                                               const Matrix3<Scalar>& dS) noexcept {
  return W * adjugate_differential(S, dS) / S.determinant();
}

/// Eq. (6), first line: dI₂ = −dg_z2/sin I, radians. Assumes dG ⟂ G (|G| = 1 kept).
template <class Scalar>
[[nodiscard]] Scalar eq6_inclination_error(Scalar inclination_deg,
                                           const Vector3<Scalar>& dG) noexcept {
  return -dG.z() / sincos_deg(inclination_deg).sin;
}

/// Eq. (6), second line: dT₂ = (sin I·dg_x2 + cos I·cos T·dg_z2)/(−sin²I·sin T), radians.
/// Assumes dG ⟂ G; infinite at sin T = 0.
template <class Scalar>
[[nodiscard]] Scalar eq6_toolface_error(Scalar inclination_deg, Scalar toolface_deg,
                                        const Vector3<Scalar>& dG) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return (i.sin * dG.x() + i.cos * t.cos * dG.z()) / (-i.sin * i.sin * t.sin);
}

/// Eq. (6), third line ("或"): dT₂ = (sin I·dg_y2 + cos I·sin T·dg_z2)/(sin²I·cos T), radians.
/// Equal to the second line only for dG ⟂ G; infinite at cos T = 0.
template <class Scalar>
[[nodiscard]] Scalar eq6_toolface_error_alt(Scalar inclination_deg, Scalar toolface_deg,
                                            const Vector3<Scalar>& dG) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return (i.sin * dG.y() + i.cos * t.sin * dG.z()) / (i.sin * i.sin * t.cos);
}

// --- Section 1.2: traditional correction (eqs. 7–12)
// -------------------------------------------------

/// Eq. (8): TC's dC ≈ [[2dS_r, −dS_0, −dS_0], [−dS_0, 2dS_r, −dS_0], [−dS_0, −dS_0, 2dS_r]]
/// (W = I, |S| ≈ 1: the adjugate differential of eq. 7).
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq8_tc_matrix_error(Scalar ds_r, Scalar ds_0) noexcept {
  Matrix3<Scalar> d = Matrix3<Scalar>::Constant(-ds_0);
  d.diagonal().setConstant(Scalar(2) * ds_r);
  return d;
}

/// Eq. (8): dG₂ = dC·g(I, T), g.
template <class Scalar>
[[nodiscard]] Vector3<Scalar> eq8_tc_vector_error(Scalar inclination_deg, Scalar toolface_deg,
                                                  Scalar ds_r, Scalar ds_0) noexcept {
  return eq8_tc_matrix_error(ds_r, ds_0) * gravity_vector_deg(inclination_deg, toolface_deg);
}

/// Eq. (10): dT₂ = −2cos T/(sin²I·sin T)·dS_r + dS_0 + cos I·(1 + cos²T + sin T·cos T)/(sin I·sin
/// T)·dS_0, radians.
template <class Scalar>
[[nodiscard]] Scalar eq10_tc_toolface_error(Scalar inclination_deg, Scalar toolface_deg,
                                            Scalar ds_r, Scalar ds_0) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return Scalar(-2) * t.cos / (i.sin * i.sin * t.sin) * ds_r + ds_0 +
         i.cos * (Scalar(1) + t.cos * t.cos + t.sin * t.cos) / (i.sin * t.sin) * ds_0;
}

/// Eq. (11): dT₂ = 2sin T/(sin²I·cos T)·dS_r − dS_0 − cos I·(1 + sin²T + sin T·cos T)/(sin I·cos
/// T)·dS_0, radians.
template <class Scalar>
[[nodiscard]] Scalar eq11_tc_toolface_error(Scalar inclination_deg, Scalar toolface_deg,
                                            Scalar ds_r, Scalar ds_0) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return Scalar(2) * t.sin / (i.sin * i.sin * t.cos) * ds_r - ds_0 -
         i.cos * (Scalar(1) + t.sin * t.sin + t.sin * t.cos) / (i.sin * t.cos) * ds_0;
}

/// Eq. (12), radians.
template <class Scalar>
struct Eq12Statistics {
  Scalar inclination_mean;          ///< dI_2aver = −2·cot I·dS_r
  Scalar inclination_peak_to_peak;  ///< dI_2p-p = 2√2·dS_0
  /// The third line, printed "dI_2aver = dS_0": by eq. (10) (whose constant term is dS_0) it is
  /// the toolface mean dT_2aver.
  Scalar toolface_mean;
};

/// Eq. (12): TC's mean and peak-to-peak errors over a toolface revolution.
template <class Scalar>
[[nodiscard]] Eq12Statistics<Scalar> eq12_tc_statistics(Scalar inclination_deg, Scalar ds_r,
                                                        Scalar ds_0) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  return {Scalar(-2) * i.cos / i.sin * ds_r, Scalar(2) * std::sqrt(Scalar(2)) * ds_0, ds_0};
}

// --- Section 1.3: average balance correction (eqs. 13–16)
// ---------------------------------------------

/// Eq. (14): ABC's dC = 2·sin²Ic·[[dS_z, 0, −dS_m], [0, dS_z, −dS_m], [0, 0, 0]] (the same for
/// every triplet of the four points, and for their mean). Equals W·d(adj S) — eq. (4) without
/// its 1/|S| and without the variation of |S|.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq14_abc_matrix_error(Scalar ic_deg, Scalar ds_z,
                                                    Scalar ds_m) noexcept {
  Matrix3<Scalar> d;
  d << ds_z, 0, -ds_m,  //
      0, ds_z, -ds_m,   //
      0, 0, 0;
  return abc_toolface_coefficient(ic_deg) * d;
}

/// Eq. (15): dG₂ = dC·g(I, T) = 2sin²Ic·[sin I·cos T·dS_z − cos I·dS_m, sin I·sin T·dS_z − cos
/// I·dS_m, 0].
template <class Scalar>
[[nodiscard]] Vector3<Scalar> eq15_abc_vector_error(Scalar ic_deg, Scalar inclination_deg,
                                                    Scalar toolface_deg, Scalar ds_z,
                                                    Scalar ds_m) noexcept {
  return eq14_abc_matrix_error(ic_deg, ds_z, ds_m) *
         gravity_vector_deg(inclination_deg, toolface_deg);
}

/// Eq. (16): dT₂ = −2sin²Ic·(sin I·cos T·dS_z − cos I·dS_m)/(sin I·sin T), radians (and dI₂ = 0).
template <class Scalar>
[[nodiscard]] Scalar eq16_abc_toolface_error(Scalar ic_deg, Scalar inclination_deg,
                                             Scalar toolface_deg, Scalar ds_z,
                                             Scalar ds_m) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return -abc_toolface_coefficient(ic_deg) * (i.sin * t.cos * ds_z - i.cos * ds_m) /
         (i.sin * t.sin);
}

// --- Section 2: equiangular interval balance correction (eqs. 17–29)
// ------------------------------------

/// Eqs. (21)–(24): the adjugate differential dS*_A of quadrant A (T = 15°, 45°, 75°) for the
/// pattern of eq. (19). Entry [r][c] is the printed dS*_{r c}, r ∈ {x, y, z}, c ∈ {1, 2, 3}:
///   dS*_x1 = −k₁sinIc·dS_z + cosIc·(dS_m − dS_a)     dS*_x2 = −k₂sinIc·dS_z + cosIc·(dS_b − dS_m)
///   dS*_x3 = sinIc·k₃·(dS_a − dS_b + dS_m)            dS*_y1 = dS*_y2 = k₃sinIc·dS_z + cosIc·(dS_a
///   − dS_b) dS*_y3 = 2sinIc·(−k₄dS_a + k₁dS_b)                 dS*_z1 = dS*_x2,  dS*_z2 = dS*_x1,
///   dS*_z3 = dS*_x3.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq21_24_eabc_adjugate_error(Scalar ic_deg, Scalar ds_a, Scalar ds_b,
                                                          Scalar ds_m, Scalar ds_z) noexcept {
  const SinCos<Scalar> c = sincos_deg(ic_deg);
  const Scalar x1 = -Scalar(k1) * c.sin * ds_z + c.cos * (ds_m - ds_a);
  const Scalar x2 = -Scalar(k2) * c.sin * ds_z + c.cos * (ds_b - ds_m);
  const Scalar x3 = c.sin * (Scalar(k3) * ds_a - Scalar(k3) * ds_b + Scalar(k3) * ds_m);
  const Scalar y1 = Scalar(k3) * c.sin * ds_z + c.cos * (ds_a - ds_b);
  const Scalar y3 = Scalar(2) * c.sin * (-Scalar(k4) * ds_a + Scalar(k1) * ds_b);
  Matrix3<Scalar> d;
  d << x1, x2, x3,  //
      y1, y1, y3,   //
      x2, x1, x3;
  return d;
}

/// Eqs. (25)–(26) as printed: dC_A = W_A·dS_A⁻¹ with
///   dC_A11 = dC_A22 = k₃sin²Ic·dS_z + 0.5sin2Ic·(−k₁dS_a − k₂dS_b + k₃dS_m)
///   dC_A12 = dC_A21 = 0.5sin2Ic·(k₂dS_a + k₁dS_b − k₃dS_m)
///   dC_A13 = dC_A23 = sin²Ic·(−k₆dS_a − k₆dS_b + k₇dS_m)
///   dC_A31 = dC_A32 = 0,   dC_A33 = sin2Ic·(−k₁dS_a − k₂dS_b + k₃dS_m).
/// Inconsistent in print: with dS_a = dS_b = dS_m = dS_z the k₃ of dC_A11 gives k₃·sin²Ic, while
/// eq. (27) and §2.4 give k₅·sin²Ic, which is what W_A·d(adj S_A) has there (tests/test_paper.cpp).
/// The other terms equal W_A·d(adj S_A): eq. (4) without 1/|S_A|.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq26_eabc_matrix_error(Scalar ic_deg, Scalar ds_a, Scalar ds_b,
                                                     Scalar ds_m, Scalar ds_z) noexcept {
  const Scalar s = sincos_deg(ic_deg).sin;
  const Scalar s2 = s * s;
  const Scalar sin_2ic = sincos_deg(Scalar(2) * ic_deg).sin;
  const Scalar c11 =
      Scalar(k3) * s2 * ds_z +
      Scalar(0.5) * sin_2ic * (-Scalar(k1) * ds_a - Scalar(k2) * ds_b + Scalar(k3) * ds_m);
  const Scalar c12 =
      Scalar(0.5) * sin_2ic * (Scalar(k2) * ds_a + Scalar(k1) * ds_b - Scalar(k3) * ds_m);
  const Scalar c13 = s2 * (-Scalar(k6) * ds_a - Scalar(k6) * ds_b + Scalar(k7) * ds_m);
  const Scalar c33 = sin_2ic * (-Scalar(k1) * ds_a - Scalar(k2) * ds_b + Scalar(k3) * ds_m);
  Matrix3<Scalar> d;
  d << c11, c12, c13,  //
      c12, c11, c13,   //
      0, 0, c33;
  return d;
}

/// Eq. (27): with equal errors everywhere (dS_z = dS_a = dS_b = dS_m),
/// dC_A = 0.13397·sin²Ic·[[1, 0, −1], [0, 1, −1], [0, 0, 0]]·dS_z.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> eq27_eabc_matrix_error(Scalar ic_deg, Scalar ds_z) noexcept {
  Matrix3<Scalar> d;
  d << 1, 0, -1,  //
      0, 1, -1,   //
      0, 0, 0;
  return eabc_toolface_coefficient(ic_deg) * ds_z * d;
}

/// Eq. (28): dG₂A = 0.13397·sin²Ic·[(sin I·cos T − cos I)·dS_z, (sin I·sin T − cos I)·dS_z, 0].
template <class Scalar>
[[nodiscard]] Vector3<Scalar> eq28_eabc_vector_error(Scalar ic_deg, Scalar inclination_deg,
                                                     Scalar toolface_deg, Scalar ds_z) noexcept {
  return eq27_eabc_matrix_error(ic_deg, ds_z) * gravity_vector_deg(inclination_deg, toolface_deg);
}

/// Eq. (29): dT₂ = 0.13397·sin²Ic·(sin I·cos T − cos I)·dS_z/(−sin I·sin T), radians (dI₂ = 0).
template <class Scalar>
[[nodiscard]] Scalar eq29_eabc_toolface_error(Scalar ic_deg, Scalar inclination_deg,
                                              Scalar toolface_deg, Scalar ds_z) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return eabc_toolface_coefficient(ic_deg) * (i.sin * t.cos - i.cos) * ds_z / (-i.sin * t.sin);
}

/// Eq. (29), second form ("或"): 0.13397·sin²Ic·(sin I·sin T − cos I)·dS_z/(sin I·cos T), radians.
template <class Scalar>
[[nodiscard]] Scalar eq29_eabc_toolface_error_alt(Scalar ic_deg, Scalar inclination_deg,
                                                  Scalar toolface_deg, Scalar ds_z) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  return eabc_toolface_coefficient(ic_deg) * (i.sin * t.sin - i.cos) * ds_z / (i.sin * t.cos);
}

}  // namespace balcal::paper
