// The paper's closed forms (include/balcal/paper.hpp) against the exact first-order model
// (include/balcal/error_model.hpp): where they agree, where they do not, with the numbers.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>

#include "balcal/balcal.hpp"
#include "balcal/error_model.hpp"
#include "balcal/paper.hpp"
#include "balcal/prediction.hpp"

namespace {

using balcal::Matrix3;
using balcal::Vector3;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
namespace paper = balcal::paper;

constexpr std::array<double, 5> paper_inclinations{{0.612, 1.206, 1.998, 3.006, 5.004}};

double sind(double deg) { return balcal::sincos_deg(deg).sin; }
double cosd(double deg) { return balcal::sincos_deg(deg).cos; }

Mat3 adjugate(const Mat3& s) { return s.determinant() * s.inverse(); }

Mat3 w_abc(double ic, int first) {  // ABC triplet starting at position `first` of 45° + 90°n
  return paper::eq20_theoretical_matrix(ic, 45.0 + 90.0 * first, 45.0 + 90.0 * ((first + 1) % 4),
                                        45.0 + 90.0 * ((first + 2) % 4));
}
Mat3 w_quadrant_a(double ic) { return paper::eq20_theoretical_matrix(ic, 15.0, 45.0, 75.0); }

/// Max |entry| of a − b relative to max |entry| of b (or to `floor` when b is 0).
double rel(const Mat3& a, const Mat3& b, double floor = 0) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), floor);
}

/// The ideal sensor M = g.
balcal::AffineSensorModel<double> ideal() { return {}; }

/// Exact first-order (dI, dT), radians, at (I, T) for the same perturbation ds of every
/// calibration reading of `design` (ideal sensor).
Eigen::Vector2d exact_common_offset(const balcal::Design<double>& design, const Vec3& ds, double i,
                                    double t) {
  const auto lin = balcal::linearize_design(design, ideal());
  REQUIRE(lin.ok());
  balcal::PositionVectors<double> p;
  p.count = design.position_count;
  for (int j = 0; j < p.count; ++j) p.values[j] = ds;
  const auto s = lin.sensitivity->attitude_sensitivity(balcal::gravity_vector_deg(i, t));
  const auto e = balcal::first_order_error(s, p.span(), Vec3::Zero());
  return {balcal::deg_to_rad(e.inclination_deg), balcal::deg_to_rad(e.toolface_deg)};
}

}  // namespace

TEST_CASE("k1..k7 are the cosines of section 2.2, printed to five places", "[paper]") {
  const double a0 = paper::interval_deg;
  CHECK(paper::k1 == Approx(cosd(2.5 * a0)).epsilon(1e-15));
  CHECK(paper::k2 == Approx(cosd(1.5 * a0) - cosd(2.5 * a0)).epsilon(1e-15));
  CHECK(paper::k3 == Approx(cosd(1.5 * a0)).epsilon(1e-15));
  CHECK(paper::k4 == Approx(cosd(0.5 * a0)).epsilon(1e-15));
  CHECK(paper::k5 == Approx(1 - cosd(a0)).epsilon(1e-15));
  CHECK(paper::k6 == Approx(cosd(2 * a0)).epsilon(1e-15));
  CHECK(paper::k7 == Approx(cosd(a0)).epsilon(1e-15));
  // The print truncates k3 (0.707107 → 0.70710); the others are rounded.
  const std::array<std::array<double, 2>, 7> printed{{{paper::k1, paper::k1_printed},
                                                      {paper::k2, paper::k2_printed},
                                                      {paper::k3, paper::k3_printed},
                                                      {paper::k4, paper::k4_printed},
                                                      {paper::k5, paper::k5_printed},
                                                      {paper::k6, paper::k6_printed},
                                                      {paper::k7, paper::k7_printed}}};
  for (const auto& k : printed) CHECK(std::abs(k[0] - k[1]) < 1e-5);
  // "14.9 times" is 2/k5 = 14.928 rounded.
  CHECK(paper::coefficient_ratio == Approx(14.928203230275509).epsilon(1e-15));
  CHECK(std::abs(paper::coefficient_ratio - paper::claimed_improvement) < 0.05);
}

TEST_CASE("the paper's coefficients 2·sin²Ic and 0.13397·sin²Ic are the determinants over cos Ic",
          "[paper]") {
  for (const double ic : paper_inclinations) {
    INFO("Ic " << ic);
    for (int q = 0; q < 4; ++q) {
      // Every ABC triplet and every EABC quadrant has the same |S| (ideal sensor, S = W).
      CHECK(std::abs(w_abc(ic, q).determinant()) ==
            Approx(paper::abc_toolface_coefficient(ic) * cosd(ic)).epsilon(1e-12));
      const Mat3 wq =
          paper::eq20_theoretical_matrix(ic, 15.0 + 90 * q, 45.0 + 90 * q, 75.0 + 90 * q);
      CHECK(wq.determinant() ==
            Approx(paper::eabc_toolface_coefficient(ic) * cosd(ic)).epsilon(1e-9));
    }
    CHECK(w_abc(ic, 0).determinant() / w_quadrant_a(ic).determinant() ==
          Approx(paper::coefficient_ratio).epsilon(1e-9));
  }
  // For scale, at Ic = 0.612°: |S_ABC| = 2.2816e-4, |S_EABC| = 1.5284e-5.
  CHECK(w_abc(0.612, 0).determinant() == Approx(2.2816e-4).epsilon(1e-4));
  CHECK(w_quadrant_a(0.612).determinant() == Approx(1.5284e-5).epsilon(1e-4));
}

TEST_CASE("eqs. 21-24 (dS*) are the exact differential of the adjugate", "[paper]") {
  // adjugate_differential itself, against a central difference of det(S)·S⁻¹.
  const Mat3 s = w_quadrant_a(1.206) + 0.01 * Mat3::Random();
  const Mat3 ds = Mat3::Random();
  const double h = 1e-6;
  const Mat3 fd = (adjugate(s + h * ds) - adjugate(s - h * ds)) / (2 * h);
  CHECK(rel(paper::adjugate_differential<double>(s, ds), fd) < 1e-8);

  for (const double ic : paper_inclinations) {
    const Mat3 w = w_quadrant_a(ic);
    const std::array<std::array<double, 4>, 5> patterns{
        {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}, {0.3, -1.2, 0.7, 2.0}}};
    for (const auto& p : patterns) {
      const Mat3 d = paper::eq19_eabc_reading_errors(p[0], p[1], p[2], p[3]);
      CHECK(rel(paper::eq21_24_eabc_adjugate_error(ic, p[0], p[1], p[2], p[3]),
                paper::adjugate_differential<double>(w, d)) < 1e-12);
    }
  }
}

TEST_CASE("eqs. 14, 26, 27 are W·d(adj S): eq. 4 without its 1/|S|", "[paper]") {
  for (const double ic : paper_inclinations) {
    INFO("Ic " << ic);
    const double s2 = sind(ic) * sind(ic);
    // Eq. 14, every ABC triplet (the paper: "whichever combination, the same expression").
    for (int q = 0; q < 4; ++q) {
      const Mat3 w = w_abc(ic, q);
      for (const auto& zm : {std::array<double, 2>{1, 0}, std::array<double, 2>{0, 1},
                             std::array<double, 2>{0.4, -0.9}}) {
        const Mat3 d = paper::eq13_abc_reading_errors(zm[0], zm[1]);
        const Mat3 wdadj = w * paper::adjugate_differential<double>(w, d);
        CHECK(rel(paper::eq14_abc_matrix_error(ic, zm[0], zm[1]), wdadj) < 1e-10);
        // The exact dC = W·d(S⁻¹) is 1/|S| times that, plus the determinant term.
        const Mat3 exact = balcal::triplet_matrix_differential<double>(w, w, d);
        CHECK(rel(exact, wdadj / w.determinant() +
                             balcal::triplet_determinant_term<double>(w, w, d)) < 1e-9);
        CHECK(rel(exact, paper::eq4_matrix_error<double>(w, w, d) +
                             balcal::triplet_determinant_term<double>(w, w, d)) < 1e-9);
      }
    }
    // Eq. 26 for dS_a, dS_b, dS_m; eq. 27 for all equal.
    const Mat3 wa = w_quadrant_a(ic);
    for (const auto& p : {std::array<double, 3>{1, 0, 0}, std::array<double, 3>{0, 1, 0},
                          std::array<double, 3>{0, 0, 1}}) {
      const Mat3 d = paper::eq19_eabc_reading_errors(p[0], p[1], p[2], 0.0);
      CHECK(rel(paper::eq26_eabc_matrix_error(ic, p[0], p[1], p[2], 0.0),
                wa * paper::adjugate_differential<double>(wa, d)) < 1e-9);
    }
    const Mat3 all_equal = paper::eq19_eabc_reading_errors(1.0, 1.0, 1.0, 1.0);
    const Mat3 wdadj_equal = wa * paper::adjugate_differential<double>(wa, all_equal);
    CHECK(rel(paper::eq27_eabc_matrix_error(ic, 1.0), wdadj_equal) < 1e-9);
    // Eq. 26's dS_z term as printed, k3·sin²Ic, is not what W·d(adj S) has (k5·sin²Ic, as in
    // eq. 27): a misprint by a factor k3/k5 = 5.278.
    const Mat3 dz = paper::eq19_eabc_reading_errors(0.0, 0.0, 0.0, 1.0);
    const Mat3 wdadj_z = wa * paper::adjugate_differential<double>(wa, dz);
    CHECK(wdadj_z(0, 0) == Approx(paper::k5 * s2).epsilon(1e-9));
    CHECK(paper::eq26_eabc_matrix_error(ic, 0.0, 0.0, 0.0, 1.0)(0, 0) / wdadj_z(0, 0) ==
          Approx(paper::k3 / paper::k5).epsilon(1e-9));
    CHECK(paper::k3 / paper::k5 == Approx(5.2779).epsilon(1e-4));
  }
  // The size of the missing 1/|S|: at Ic = 1.206°, an x/y error dS_m of every ABC reading moves
  // C₁₃ by −2·sin²Ic = −8.86e-4 per unit in eq. 14, by −1/cos Ic = −1.000222 exactly.
  const Mat3 w = w_abc(1.206, 0);
  const Mat3 exact =
      balcal::triplet_matrix_differential<double>(w, w, paper::eq13_abc_reading_errors(0.0, 1.0));
  CHECK(exact(0, 2) == Approx(-1.0 / cosd(1.206)).epsilon(1e-10));
  CHECK(exact(0, 2) == Approx(-1.000222).epsilon(1e-6));
  CHECK(paper::eq14_abc_matrix_error(1.206, 0.0, 1.0)(0, 2) == Approx(-8.8596e-4).epsilon(1e-4));
}

TEST_CASE(
    "the determinant-variation term only rescales G: harmless through atan2, not through eq. 6",
    "[paper]") {
  const double ic = 1.206;
  for (const Mat3& w : {w_abc(ic, 0), w_quadrant_a(ic)}) {
    for (const Mat3& d : {paper::eq13_abc_reading_errors(1.0, 0.0),
                          paper::eq19_eabc_reading_errors(0.3, -1.2, 0.7, 2.0)}) {
      const Mat3 det_term = balcal::triplet_determinant_term<double>(w, w, d);
      const double tau = (w.inverse() * d).trace();          // d|S|/|S|
      CHECK(rel(det_term, -tau * Mat3::Identity()) < 1e-9);  // C = I for the ideal sensor
      for (const double t : {0.0, 37.0, 100.0, 200.0}) {
        const Vec3 g = balcal::gravity_vector_deg(ic, t);
        const Vec3 dg = det_term * g;
        const auto grad = balcal::attitude_gradient<double>(g);
        CHECK(std::abs(grad.toolface.dot(dg)) < 1e-12 * grad.toolface.norm() * dg.norm());
        CHECK(std::abs(grad.inclination.dot(dg)) < 1e-12 * grad.inclination.norm() * dg.norm());
      }
    }
  }
  // The dS_z pattern of eq. 13 has d|S|/|S| = 1/cos Ic: dG = −G/cos Ic. Eq. 6 turns that pure
  // change of |G| into a toolface error of cos T/(cos Ic·sin²I·sin T) rad: −398.1 rad per unit
  // error at I = Ic = 1.206°, T = 100°; the exact change is 0.
  const Vec3 g = balcal::gravity_vector_deg(ic, 100.0);
  const Vec3 dg = -g / cosd(ic);
  const double eq6 = paper::eq6_toolface_error(ic, 100.0, dg);
  CHECK(eq6 == Approx(cosd(100.0) / (cosd(ic) * sind(ic) * sind(ic) * sind(100.0))).epsilon(1e-12));
  CHECK(eq6 == Approx(-398.1).epsilon(1e-3));
}

TEST_CASE("eq. 6 is right for dG ⟂ G only, and singular where the exact gradient is not",
          "[paper]") {
  for (const double i : paper_inclinations) {
    for (const double t : {10.0, 37.0, 100.0, 200.0, 300.0}) {
      const Vec3 g = balcal::gravity_vector_deg(i, t);
      const Eigen::Matrix<double, 3, 2> dg = balcal::gravity_jacobian(i, t);
      // A pure toolface change δ and a pure inclination change δ: eq. 6 recovers δ.
      CHECK(paper::eq6_toolface_error(i, t, Vec3(dg.col(1))) == Approx(1.0).epsilon(1e-9));
      CHECK(paper::eq6_toolface_error_alt(i, t, Vec3(dg.col(1))) == Approx(1.0).epsilon(1e-9));
      CHECK(paper::eq6_inclination_error(i, Vec3(dg.col(0))) == Approx(1.0).epsilon(1e-9));
      // A change of |G| alone: exact 0, eq. 6's two forms disagree with it and with each other.
      const auto grad = balcal::attitude_gradient<double>(g);
      CHECK(std::abs(grad.toolface.dot(g)) < 1e-12 * grad.toolface.norm());
      CHECK(paper::eq6_toolface_error(i, t, g) ==
            Approx(-cosd(t) / (sind(i) * sind(i) * sind(t))).epsilon(1e-9));
      CHECK(paper::eq6_toolface_error_alt(i, t, g) ==
            Approx(sind(t) / (sind(i) * sind(i) * cosd(t))).epsilon(1e-9));
    }
  }
  // At T = 0° eq. 6 (first form) divides by sin T = 0; the exact gradient is finite there.
  const Vec3 g0 = balcal::gravity_vector_deg(1.206, 0.0);
  CHECK_FALSE(std::isfinite(paper::eq6_toolface_error(1.206, 0.0, Vec3(0, 1e-5, 0))));
  CHECK(balcal::attitude_gradient<double>(g0).toolface.allFinite());
}

TEST_CASE(
    "eqs. 10, 16 and 29 follow from eqs. 8, 15 and 28 through eq. 6 (the transcription is "
    "consistent)",
    "[paper]") {
  for (const double i : paper_inclinations) {
    for (const double t : {10.0, 37.0, 100.0, 200.0, 300.0}) {
      const double dsr = 0.7, ds0 = -0.4;
      CHECK(paper::eq10_tc_toolface_error(i, t, dsr, ds0) ==
            Approx(paper::eq6_toolface_error(i, t, paper::eq8_tc_vector_error(i, t, dsr, ds0)))
                .epsilon(1e-9));
      CHECK(paper::eq11_tc_toolface_error(i, t, dsr, ds0) ==
            Approx(paper::eq6_toolface_error_alt(i, t, paper::eq8_tc_vector_error(i, t, dsr, ds0)))
                .epsilon(1e-9));
      const double ic = 1.206;
      CHECK(
          paper::eq16_abc_toolface_error(ic, i, t, 0.3, 0.8) ==
          Approx(paper::eq6_toolface_error(i, t, paper::eq15_abc_vector_error(ic, i, t, 0.3, 0.8)))
              .epsilon(1e-9));
      CHECK(paper::eq29_eabc_toolface_error(ic, i, t, 0.8) ==
            Approx(paper::eq6_toolface_error(i, t, paper::eq28_eabc_vector_error(ic, i, t, 0.8)))
                .epsilon(1e-9));
      CHECK(
          paper::eq29_eabc_toolface_error_alt(ic, i, t, 0.8) ==
          Approx(paper::eq6_toolface_error_alt(i, t, paper::eq28_eabc_vector_error(ic, i, t, 0.8)))
              .epsilon(1e-9));
      // And the paper's 14.9×: eq. 16 over eq. 29 with dS_z = dS_m is exactly 2/k5.
      CHECK(paper::eq16_abc_toolface_error(ic, i, t, 0.8, 0.8) /
                paper::eq29_eabc_toolface_error(ic, i, t, 0.8) ==
            Approx(paper::coefficient_ratio).epsilon(1e-12));
    }
  }
}

TEST_CASE(
    "equal-precision errors (§2.3): exact toolface errors of ABC and EABC-mean are equal, not "
    "14.9x "
    "apart",
    "[paper]") {
  // The paper's pattern, dS_z = dS_a = dS_b = dS_m = dS: every calibration reading off by the same
  // dS on every axis. Exactly, every design calibrated at Ic then maps M to G − C·δ·cos I/cos Ic
  // (δ = dS·(1, 1, 1)): dT = dS·(sin T − cos T)·cos I/(sin I·cos Ic), dI = −dS·cos I·[cos I·(cos T
  // + sin T) − sin I]/cos Ic — the same for BC, ABC, EABC (mean or sector) and LS.
  const double ds = 1e-5;
  for (const double ic : paper_inclinations) {
    for (const double i : {ic, 3.0}) {
      for (const double t : {0.0, 15.0, 45.0, 100.0, 200.0, 300.0}) {
        INFO("Ic " << ic << " I " << i << " T " << t);
        const Eigen::Vector2d abc =
            exact_common_offset(balcal::abc_design<double>(ic), Vec3::Constant(ds), i, t);
        const double dt = ds * (sind(t) - cosd(t)) * cosd(i) / (sind(i) * cosd(ic));
        const double di = -ds * cosd(i) * (cosd(i) * (cosd(t) + sind(t)) - sind(i)) / cosd(ic);
        CHECK(abc(1) == Approx(dt).margin(1e-12 * std::abs(ds / sind(i))));
        CHECK(abc(0) == Approx(di).margin(1e-13));
        for (const auto& d : {balcal::bc_design<double>(ic), balcal::eabc_mean_design<double>(ic),
                              balcal::eabc_design<double>(ic), balcal::ls_design<double>(ic)}) {
          const Eigen::Vector2d e = exact_common_offset(d, Vec3::Constant(ds), i, t);
          CHECK(e(1) == Approx(abc(1)).margin(1e-9 * std::abs(ds / sind(i))));
          CHECK(e(0) == Approx(abc(0)).margin(1e-13));
        }
      }
    }
  }
  // The numbers at I = Ic = 1.206°, T = 100°, per unit dS: exact dT = 55.04 rad for ABC and EABC;
  // eq. 16 gives 0.04289 (ABC), eq. 29 0.002873 (EABC).
  const double ic = 1.206;
  CHECK(exact_common_offset(balcal::abc_design<double>(ic), Vec3::Constant(1e-5), ic, 100.0)(1) /
            1e-5 ==
        Approx(55.04).epsilon(1e-3));
  CHECK(exact_common_offset(balcal::eabc_mean_design<double>(ic), Vec3::Constant(1e-5), ic,
                            100.0)(1) /
            1e-5 ==
        Approx(55.04).epsilon(1e-3));
  CHECK(paper::eq16_abc_toolface_error(ic, ic, 100.0, 1.0, 1.0) == Approx(0.04289).epsilon(1e-3));
  CHECK(paper::eq29_eabc_toolface_error(ic, ic, 100.0, 1.0) == Approx(0.002873).epsilon(1e-3));
  // §2.4: the dS_z term (coefficients 2·sin²Ic and 0.13397·sin²Ic in the paper) moves no
  // toolface at all, exactly: a z error of every reading only changes g_z.
  for (const auto& d : {balcal::abc_design<double>(ic), balcal::eabc_mean_design<double>(ic)}) {
    for (const double t : {15.0, 100.0, 200.0}) {
      CHECK(std::abs(exact_common_offset(d, Vec3(0, 0, 1e-5), ic, t)(1)) < 1e-15);
    }
  }
  CHECK(paper::eq16_abc_toolface_error(ic, ic, 100.0, 1.0, 0.0) != 0.0);
}

TEST_CASE(
    "random calibration noise: EABC-mean's toolface sigma is 6.12x ABC's, where the paper claims "
    "1/14.9",
    "[paper]") {
  // Independent noise σ on every axis of every calibration reading, ideal sensor, evaluated at
  // I = Ic. Exactly: σ_T = σ·√c/sin I rad with c = 0.75 for ABC (= LS on its 4 points), 0.25 for
  // LS on EABC's 12, 28.1064 for EABC (mean) — independent of T and of Ic. So EABC is
  // √(28.1064/0.75) = 6.1217 times worse than ABC, not 14.9 times better.
  const double sigma = 1e-5;
  const auto noise = balcal::ReadingNoise<double>::isotropic(sigma, 0.0);
  const auto sigma_t = [&](const balcal::Design<double>& d, double i, double t) {
    const auto lin = balcal::linearize_design(d, ideal());
    REQUIRE(lin.ok());
    const balcal::ErrorPredictor<double> p(*lin.sensitivity, ideal(), noise);
    return balcal::deg_to_rad(p.point(i, t).sigma.toolface_deg);
  };
  for (const double ic : paper_inclinations) {
    for (const double t : {0.0, 15.0, 45.0, 100.0, 200.0, 300.0}) {
      INFO("Ic " << ic << " T " << t);
      const double unit = sigma / sind(ic);
      const double abc = sigma_t(balcal::abc_design<double>(ic), ic, t);
      const double eabc = sigma_t(balcal::eabc_mean_design<double>(ic), ic, t);
      const double ls = sigma_t(balcal::ls_design<double>(ic), ic, t);
      CHECK(abc == Approx(std::sqrt(0.75) * unit).epsilon(1e-9));
      CHECK(ls == Approx(std::sqrt(0.25) * unit).epsilon(1e-9));
      CHECK(eabc == Approx(std::sqrt(28.10641) * unit).epsilon(1e-6));
      CHECK(eabc / abc == Approx(6.12170).epsilon(1e-5));
    }
  }
  // Away from Ic the ratio changes but stays above 4.6 (Ic = 0.612°: 5.385 at I = 1°, 4.730 at 3°).
  CHECK(sigma_t(balcal::eabc_mean_design<double>(0.612), 1.0, 37.0) /
            sigma_t(balcal::abc_design<double>(0.612), 1.0, 37.0) ==
        Approx(5.3853).epsilon(1e-4));
  CHECK(sigma_t(balcal::eabc_mean_design<double>(0.612), 3.0, 37.0) /
            sigma_t(balcal::abc_design<double>(0.612), 3.0, 37.0) ==
        Approx(4.7301).epsilon(1e-4));
}

TEST_CASE("TC, eq. 12 against the exact model over the 72-point revolution", "[paper]") {
  // Eq. 7's pattern on TC's three readings (S = W = I): diagonal dS_r, off-diagonal dS_0.
  const auto lin = balcal::linearize_design(balcal::tc_design<double>(), ideal());
  REQUIRE(lin.ok());
  const auto stats = [&](double i, double dsr, double ds0) {
    const Mat3 d = paper::eq7_tc_reading_errors(dsr, ds0);
    balcal::PositionVectors<double> p;
    p.count = 3;
    for (int j = 0; j < 3; ++j) p.values[j] = d.col(j);
    balcal::SeriesAccumulator<double> di, dt;
    for (int k = 0; k < 72; ++k) {
      const auto s = lin.sensitivity->attitude_sensitivity(balcal::gravity_vector_deg(i, 5.0 * k));
      const auto e = balcal::first_order_error(s, p.span(), Vec3::Zero());
      di.add(balcal::deg_to_rad(e.inclination_deg));
      dt.add(balcal::deg_to_rad(e.toolface_deg));
    }
    return std::array<balcal::SeriesStats<double>, 2>{di.result(), dt.result()};
  };
  for (const double i : paper_inclinations) {
    INFO("I " << i);
    // dS_r alone is a scale error of every axis: exactly no attitude error. Eq. 12 gives
    // dI_aver = −2·cot I·dS_r (−95.0 per unit at 1.206°).
    const auto r = stats(i, 1.0, 0.0);
    CHECK(r[0].max_abs < 1e-13);
    CHECK(r[1].max_abs < 1e-13);
    CHECK(paper::eq12_tc_statistics(i, 1.0, 0.0).inclination_mean ==
          Approx(-2 * cosd(i) / sind(i)).epsilon(1e-12));
    // dS_0 alone: exact means 0 (eq. 12: dT_aver = dS_0); exact dI p-p 2√2·cos 2I·dS_0 (eq. 12:
    // 2√2·dS_0, which agrees to cos 2I ≥ 0.9848 here).
    const auto o = stats(i, 0.0, 1.0);
    CHECK(std::abs(o[0].mean) < 1e-12);
    CHECK(std::abs(o[1].mean) < 1e-11);
    CHECK(o[0].peak_to_peak == Approx(2 * std::sqrt(2.0) * cosd(2 * i)).epsilon(1e-9));
    const auto eq12 = paper::eq12_tc_statistics(i, 0.0, 1.0);
    CHECK(eq12.inclination_peak_to_peak == Approx(2 * std::sqrt(2.0)).epsilon(1e-15));
    CHECK(eq12.toolface_mean == 1.0);
  }
  // The exact toolface p-p the paper does not give: 134.36·dS_0 rad at 1.206°, 264.79 at 0.612°.
  CHECK(stats(1.206, 0.0, 1.0)[1].peak_to_peak == Approx(134.356).epsilon(1e-5));
  CHECK(stats(0.612, 0.0, 1.0)[1].peak_to_peak == Approx(264.789).epsilon(1e-5));
}
