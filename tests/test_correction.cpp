// The correction engine: ideal and affine sensors for every method, the matrix layout (C = K⁻¹,
// not its transpose), the sector rule, the EABC figures (relative determinant, condition
// numbers) and every failure status.

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "core_test_support.hpp"

using balcal::AttitudeStatus;
using balcal::CalibrationLimits;
using balcal::CalibrationStatus;
using balcal::CombineRule;
using balcal::Correction;
using balcal::Design;
using balcal::Matrix3;
using balcal::Vector3;
using balcal_test::AffineSensor;
using balcal_test::Tol;

namespace {

template <class S>
struct Method {
  const char* name;
  Design<S> design;
};

/// The six methods that are exact for an affine sensor at Ic.
template <class S>
std::vector<Method<S>> balance_methods(S ic) {
  return {{"BC", balcal::bc_design(ic)},
          {"ABC", balcal::abc_design(ic)},
          {"EABC-mean", balcal::eabc_mean_design(ic)},
          {"EABC", balcal::eabc_design(ic)},
          {"EABC-blend", balcal::eabc_blend_design(ic)},
          {"LS", balcal::ls_design(ic)}};
}

template <class S>
std::vector<Method<S>> all_methods(S ic) {
  std::vector<Method<S>> m = balance_methods(ic);
  m.insert(m.begin(), Method<S>{"TC", balcal::tc_design<S>()});
  return m;
}

template <class S>
Correction<S> calibrated(const Design<S>& d, const AffineSensor& sensor) {
  const auto readings = balcal_test::readings_of(d, sensor);
  const balcal::CalibrationResult<S> r = balcal::calibrate(d, readings.span());
  INFO(d.name << ": " << balcal::to_string(r.status) << " group " << r.group << " figure "
              << r.figure);
  REQUIRE(r.ok());
  REQUIRE(r.correction.has_value());
  CHECK(r.group == -1);
  CHECK(r.position == -1);
  return *r.correction;
}

const double calibration_inclinations[] = {0.612, 1.206, 5.004};

/// A known non-symmetric scale/misalignment matrix: K⁻¹ and K⁻ᵀ differ by about 0.1.
Eigen::Matrix3d known_k() {
  Eigen::Matrix3d k;
  k << 1.02, 0.05, -0.03,  //
      -0.04, 0.97, 0.06,   //
      0.02, -0.07, 1.01;
  return k;
}

}  // namespace

TEMPLATE_TEST_CASE("ideal sensor M = g: every method has zero error at every toolface",
                   "[correction]", float, double) {
  using S = TestType;
  const AffineSensor ideal = balcal_test::ideal_sensor();
  const S tol = Tol<S>::ideal_deg;
  for (const double ic_d : calibration_inclinations) {
    const S ic = static_cast<S>(ic_d);
    for (const Method<S>& m : all_methods(ic)) {
      const Correction<S> c = calibrated(m.design, ideal);
      CHECK(c.rule() == m.design.rule);
      for (const S inc : {S(0.612), S(1.206), S(3.006), S(5.004), S(30), S(90), S(150)}) {
        const auto e = balcal_test::sweep_errors(c, ideal, inc);
        INFO(m.name << " at Ic = " << ic << "°, evaluated at I = " << inc << "°");
        CHECK(e.points == 73);
        CHECK(e.not_ok == 0);
        CHECK(e.max_abs_dt_deg <= tol);
        CHECK(e.max_abs_di_deg <= tol);
      }
      // Vertical: the inclination is still exact.
      const auto v = balcal::solve_attitude_deg<S>(c.apply(ideal.reading_deg(S(0), S(0))));
      CHECK(v.inclination_valid());
      CHECK(v.inclination_deg <= tol);
    }
  }
  // TC from exact x-up, y-up, z-up readings is exactly the identity.
  const Correction<S> tc = calibrated(balcal::tc_design<S>(), ideal);
  CHECK(tc.matrix() == Matrix3<S>::Identity());
  CHECK(tc.group_matrix(0) == Matrix3<S>::Identity());
}

TEMPLATE_TEST_CASE("affine sensor M = K g + b: balance methods and LS are exact at Ic",
                   "[correction]", float, double) {
  using S = TestType;
  const S tol = Tol<S>::affine_deg;
  for (const double scale : {1.0, 5.0}) {  // g, and volts at 5 V/g
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      const AffineSensor sensor = balcal_test::random_affine_sensor(seed, scale);
      for (const double ic_d : calibration_inclinations) {
        const S ic = static_cast<S>(ic_d);
        for (const Method<S>& m : balance_methods(ic)) {
          const Correction<S> c = calibrated(m.design, sensor);
          const auto e = balcal_test::sweep_errors(c, sensor, ic);
          INFO(m.name << ", seed " << seed << ", scale " << scale << ", Ic = " << ic << "°");
          CHECK(e.not_ok == 0);
          CHECK(e.max_abs_dt_deg <= tol);
          CHECK(e.max_abs_di_deg <= tol);
          // Exactness is a property of Ic only: 30° away the bias is no longer absorbed.
          const auto away = balcal_test::sweep_errors(c, sensor, ic + S(30));
          CHECK(away.max_abs_dt_deg + away.max_abs_di_deg > S(10) * tol);
        }
      }
    }
  }
}

TEMPLATE_TEST_CASE(
    "affine sensor: TC leaves a toolface error of order b/k, far above balance methods",
    "[correction][tc]", float, double) {
  using S = TestType;
  constexpr double rad = 180.0 / std::numbers::pi;
  for (const double scale : {1.0, 5.0}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      const AffineSensor sensor = balcal_test::random_affine_sensor(seed, scale);
      const Correction<S> tc = calibrated(balcal::tc_design<S>(), sensor);
      // b/k: the horizontal bias over the scale factor, radians (scale·b_g over scale·K).
      const double estimate_deg = sensor.model.b.head<2>().norm() / scale * rad;
      // TC's exact error: with A = K + b·1ᵀ (the TC reading matrix),
      // C·M = g + A⁻¹b·(1 − gx − gy − gz). It vanishes at I = 0 and grows like sin I, so the
      // toolface error tends to a constant of order b/k near vertical.
      const Eigen::Matrix3d a = sensor.model.K + sensor.model.b * Eigen::RowVector3d::Ones();
      const Eigen::Vector3d a_inv_b = a.inverse() * sensor.model.b;

      std::array<double, 3> tc_max{};
      for (int i = 0; i < 3; ++i) {
        const S ic = static_cast<S>(calibration_inclinations[i]);
        INFO("seed " << seed << ", scale " << scale << ", I = " << ic << "°, b/k = " << estimate_deg
                     << "°");
        const auto e = balcal_test::sweep_errors(tc, sensor, ic);
        tc_max[i] = double(e.max_abs_dt_deg);
        double balance_max = 0;
        for (const Method<S>& m : balance_methods(ic)) {
          balance_max =
              std::max(balance_max,
                       double(balcal_test::sweep_errors(calibrated(m.design, sensor), sensor, ic)
                                  .max_abs_dt_deg));
        }
        INFO("TC max |dT| = " << tc_max[i] << "°, balance methods max |dT| = " << balance_max
                              << "°");
        CHECK(tc_max[i] >= 100.0 * balance_max);
        CHECK(tc_max[i] >= 100.0 * double(Tol<S>::affine_deg));
        CHECK(tc_max[i] >= estimate_deg / 3.0);
        CHECK(tc_max[i] <= estimate_deg * 3.0);

        // Point by point against the closed form, evaluated in double.
        const double ic_rad = double(balcal::deg_to_rad(ic));
        // Rounding of the readings and of C·M, a few ε over sin I (measured 0.4·ε/sin I).
        const double tol_deg =
            4.0 * double(std::numeric_limits<S>::epsilon()) / std::sin(ic_rad) * rad;
        double worst = 0;
        for (int k = 0; k <= 72; ++k) {
          const S t = S(5) * static_cast<S>(k);
          const Eigen::Vector3d g = balcal::gravity_vector_deg(double(ic), double(t));
          const Eigen::Vector3d predicted = g + a_inv_b * (1.0 - g.sum());
          const auto ap = balcal::solve_attitude_deg<double>(predicted);
          const auto as = balcal::solve_attitude_deg<S>(tc.apply(sensor.reading_deg(ic, t)));
          REQUIRE(as.status == AttitudeStatus::ok);
          const double dt_pred = balcal::toolface_error_deg(ap.toolface_deg, double(t));
          const double dt = double(balcal::toolface_error_deg(as.toolface_deg, t));
          worst = std::max(worst, std::abs(dt - dt_pred));
        }
        INFO("worst |dT − closed form| = " << worst << "°, bound " << tol_deg << "°");
        CHECK(worst <= tol_deg);
      }
      // Not b/(k·sin I): from I = 0.612° to 5.004° sin I grows 8.2 times, TC's error stays put.
      CHECK(tc_max[0] / tc_max[2] == Approx(1.0).epsilon(0.25));
    }
  }
}

TEMPLATE_TEST_CASE("matrix layout: a non-symmetric K is recovered as C = K^-1, not its transpose",
                   "[correction][layout]", float, double) {
  using S = TestType;
  const Eigen::Matrix3d k = known_k();
  for (const double scale : {1.0, 5.0}) {
    AffineSensor sensor;
    sensor.model.K = scale * k;
    const Matrix3<S> k_inv = (k.inverse() / scale).cast<S>();
    const Matrix3<S> k_inv_t = k_inv.transpose();
    REQUIRE(double(balcal_test::max_abs_diff(k_inv, k_inv_t)) > 0.09 / scale);
    const S eps = std::numeric_limits<S>::epsilon();

    const Correction<S> tc = calibrated(balcal::tc_design<S>(), sensor);
    INFO("scale " << scale << "\nTC C =\n" << tc.matrix() << "\nK^-1 =\n" << k_inv);
    // Forward error of a solve: a few ε times the condition number (measured 0.36·ε·cond).
    CHECK(balcal_test::max_abs_diff(tc.matrix(), k_inv) <= S(2) * eps * tc.condition());
    CHECK(double(balcal_test::max_abs_diff(tc.matrix(), k_inv_t)) > 0.09 / scale);
    // Rows versus columns, directly: C maps each raw axis reading back to its unit axis.
    for (int axis = 0; axis < 3; ++axis) {
      const Vector3<S> m = (scale * k.col(axis)).cast<S>();
      CHECK(balcal_test::max_abs_diff(tc.apply(m), Vector3<S>::Unit(axis)) <= S(8) * eps);
    }

    for (const S ic : {S(0.612), S(1.206), S(5.004)}) {
      const Correction<S> eabc = calibrated(balcal::eabc_mean_design(ic), sensor);
      INFO("Ic = " << ic << ", EABC-mean C =\n" << eabc.matrix());
      const S tol = S(2) * eps * eabc.condition() / S(scale);
      CHECK(balcal_test::max_abs_diff(eabc.matrix(), k_inv) <= tol);
      CHECK(double(balcal_test::max_abs_diff(eabc.matrix(), k_inv_t)) > 0.09 / scale);
      REQUIRE(eabc.group_count() == 4);
      for (int g = 0; g < 4; ++g) {
        INFO("group " << g);
        CHECK(balcal_test::max_abs_diff(eabc.group_matrix(g), k_inv) <= tol);
        CHECK(double(balcal_test::max_abs_diff(eabc.group_matrix(g), k_inv_t)) > 0.09 / scale);
      }
    }
  }
}

TEMPLATE_TEST_CASE("sector rule: quadrant q for toolface in [90q, 90q + 90)",
                   "[correction][sector]", float, double) {
  using S = TestType;
  AffineSensor sensor;
  sensor.model.K = 5.0 * known_k();
  sensor.model.b = 5.0 * Eigen::Vector3d(4e-4, -7e-4, 2e-4);
  const S ic = S(1.206);
  const Correction<S> c = calibrated(balcal::eabc_design(ic), sensor);
  REQUIRE(c.rule() == CombineRule::sector);
  REQUIRE(c.group_count() == 4);
  CHECK(c.sector_origin_deg() == S(0));
  // Within 0.01° of a boundary only at Ic, where the correction is exact; elsewhere the bias
  // moves the toolface by up to b/k ≈ 0.05°.
  for (int q = 0; q < 4; ++q) {
    for (const S offset : {S(0.01), S(15), S(45), S(75), S(89.99)}) {
      for (const S inc : {S(0.612), ic, S(5.004), S(60)}) {
        if (inc != ic && (offset < S(1) || offset > S(89))) continue;
        const S t = S(90) * static_cast<S>(q) + offset;
        const Vector3<S> m = sensor.reading_deg(inc, t);
        INFO("T = " << t << "°, I = " << inc << "°");
        CHECK(c.sector_of(m) == q);
        CHECK(c.matrix_for(m) == c.group_matrix(q));
        CHECK(c.apply(m) == Vector3<S>(c.group_matrix(q) * m));
      }
    }
  }
  // Along the tool axis the toolface is undefined: no sector, the mean matrix.
  const Vector3<S> along_axis = c.matrix().inverse().col(2);  // matrix()·M = e_z to rounding
  CHECK(c.sector_of(along_axis) == -1);
  CHECK(c.matrix_for(along_axis) == c.matrix());
  CHECK(c.matrix_for(Vector3<S>::Zero()) == c.matrix());

  // Other rules have no sectors.
  const Correction<S> mean = calibrated(balcal::eabc_mean_design(ic), sensor);
  CHECK(mean.sector_of(sensor.reading_deg(ic, S(100))) == -1);
  CHECK(mean.matrix_for(sensor.reading_deg(ic, S(100))) == mean.matrix());
  const Correction<S> ls = calibrated(balcal::ls_design(ic), sensor);
  CHECK(ls.group_count() == 0);
  CHECK(ls.sector_of(sensor.reading_deg(ic, S(100))) == -1);

  // Phase 0: sectors start at −15°, so 350° is in sector 0 and 80° in sector 1.
  const Correction<S> p0 =
      calibrated(balcal::equiangular_design(ic, 12, S(0), 3, CombineRule::sector), sensor);
  CHECK(p0.sector_origin_deg() == S(-15));
  CHECK(p0.sector_of(sensor.reading_deg(ic, S(350))) == 0);
  CHECK(p0.sector_of(sensor.reading_deg(ic, S(10))) == 0);
  CHECK(p0.sector_of(sensor.reading_deg(ic, S(80))) == 1);
  CHECK(p0.sector_of(sensor.reading_deg(ic, S(340))) == 3);
}

TEMPLATE_TEST_CASE("sector rule applies each quadrant's own matrix when they differ",
                   "[correction][sector]", float, double) {
  using S = TestType;
  const S ic = S(0.612);
  const Design<S> d = balcal::eabc_design(ic);
  // A sensor that is not affine (a toolface-dependent error at the calibration points) makes the
  // four quadrant matrices differ.
  auto readings = balcal_test::readings_of(d, balcal_test::ideal_sensor());
  for (int i = 0; i < d.position_count; ++i) {
    readings.values[i].x() += S(1e-4) * static_cast<S>(i % 5);
    readings.values[i].y() -= S(2e-4) * static_cast<S>(i % 3);
  }
  const auto r = balcal::calibrate(d, readings.span());
  REQUIRE(r.ok());
  const Correction<S>& c = *r.correction;
  for (int g = 1; g < 4; ++g)
    CHECK(balcal_test::max_abs_diff(c.group_matrix(g), c.group_matrix(0)) > S(1e-3));
  const Matrix3<S> mean =
      (c.group_matrix(0) + c.group_matrix(1) + c.group_matrix(2) + c.group_matrix(3)) / S(4);
  CHECK(balcal_test::max_abs_diff(c.matrix(), mean) <=
        S(8) * std::numeric_limits<S>::epsilon() * mean.norm());
  for (int k = 0; k < 72; ++k) {
    const S t = S(5) * static_cast<S>(k) + S(2.5);
    const Vector3<S> m = balcal::gravity_vector_deg(ic, t);
    const auto mean_attitude = balcal::solve_attitude_deg<S>(c.matrix() * m);
    REQUIRE(mean_attitude.toolface_valid());
    const int q = static_cast<int>(std::floor(mean_attitude.toolface_deg / S(90)));
    INFO("T = " << t << "°, toolface with the mean matrix " << mean_attitude.toolface_deg << "°");
    CHECK(c.sector_of(m) == q);
    CHECK(c.apply(m) == Vector3<S>(c.group_matrix(q) * m));
  }
}

TEMPLATE_TEST_CASE("EABC figures: relative determinant and condition numbers", "[correction][eabc]",
                   float, double) {
  using S = TestType;
  const double k5 = 1.0 - std::cos(30.0 * std::numbers::pi / 180.0);
  for (const double ic_d : {0.612, 1.206, 3.006, 5.004}) {
    const S ic = static_cast<S>(ic_d);
    const double si = std::sin(double(balcal::deg_to_rad(ic)));
    const double ci = std::cos(double(balcal::deg_to_rad(ic)));
    // Ideal data: unit columns, so the relative determinant is sin²Ic·cosIc·k5.
    const Correction<S> e = calibrated(balcal::eabc_mean_design(ic), balcal_test::ideal_sensor());
    const Correction<S> a = calibrated(balcal::abc_design(ic), balcal_test::ideal_sensor());
    for (int g = 0; g < 4; ++g) {
      INFO("Ic = " << ic << "°, group " << g);
      CHECK(double(e.group_relative_det(g)) ==
            Approx(si * si * ci * k5).epsilon(double(Tol<S>::det_relative)));
      CHECK(double(a.group_relative_det(g)) ==
            Approx(si * si * ci * 2.0).epsilon(double(Tol<S>::det_relative)));
      CHECK(double(a.group_relative_det(g) / e.group_relative_det(g)) ==
            Approx(2.0 / k5).epsilon(2 * double(Tol<S>::det_relative)));
    }
    // Affine data: |det S|/∏‖s_k‖ = |det K'|·sin²Ic·cosIc·k5/∏‖K'·w_k‖ with K' = K + b·e_zᵀ/cos Ic
    // (at one inclination the bias is a linear map of g), computed independently in double.
    const AffineSensor sensor = balcal_test::random_affine_sensor(7, 5.0);
    const Design<S> d = balcal::eabc_mean_design(ic);
    const Correction<S> ce = calibrated(d, sensor);
    const Eigen::Matrix3d kp = sensor.model.K + sensor.model.b * Eigen::RowVector3d(0, 0, 1.0 / ci);
    for (int g = 0; g < 4; ++g) {
      double norms = 1;
      for (int k = 0; k < 3; ++k) {
        const auto& p = d.positions[d.groups[g][k]];
        norms *=
            (kp * balcal::gravity_vector_deg(double(p.inclination_deg), double(p.toolface_deg)))
                .norm();
      }
      const double expected = std::abs(kp.determinant()) * si * si * ci * k5 / norms;
      INFO("affine, Ic = " << ic << "°, group " << g);
      CHECK(double(ce.group_relative_det(g)) ==
            Approx(expected).epsilon(double(Tol<S>::det_relative)));
    }
  }
  // At Ic = 0.612°: quoted in correction.hpp as 1482 (EABC quadrant) and 199 (ABC triplet);
  // limits' reference relative determinant 1.53e-5.
  const S ic = S(0.612);
  const Correction<S> e = calibrated(balcal::eabc_mean_design(ic), balcal_test::ideal_sensor());
  const Correction<S> a = calibrated(balcal::abc_design(ic), balcal_test::ideal_sensor());
  const Correction<S> b = calibrated(balcal::bc_design(ic), balcal_test::ideal_sensor());
  const Correction<S> ls = calibrated(balcal::ls_design(ic), balcal_test::ideal_sensor());
  for (int g = 0; g < 4; ++g) {
    INFO("group " << g << ": EABC-mean " << e.group_condition(g) << ", ABC "
                  << a.group_condition(g));
    CHECK(e.group_condition(g) >= S(1482));
    CHECK(e.group_condition(g) <= S(1488));
    CHECK(a.group_condition(g) == Approx(198.59).epsilon(1e-3));
  }
  CHECK(e.condition() == Approx(double(e.group_condition(0))).epsilon(1e-6));
  CHECK(b.condition() == Approx(198.59).epsilon(1e-3));
  CHECK(ls.condition() == Approx(132.39).epsilon(1e-3));  // 12 points: better than any triplet
  CHECK(double(e.group_relative_det(0)) == Approx(1.53e-5).epsilon(0.01));
  CHECK(e.group_condition(0) / a.group_condition(0) == Approx(7.465).epsilon(1e-3));
}

TEMPLATE_TEST_CASE("figures are scale-free: readings of any magnitude calibrate alike",
                   "[correction][eabc]", float, double) {
  // Raw counts or microvolts: the relative determinant and the condition number must not
  // depend on the unit. In float the product of three column norms overflows above ~1e13 and
  // underflows below ~1e-13; the figures are computed so that neither happens.
  using S = TestType;
  const S ic = S(1.206);
  const Design<S> d = balcal::eabc_mean_design(ic);
  const Correction<S> unit = calibrated(d, balcal_test::ideal_sensor());
  const S tol = std::is_same_v<S, float> ? S(1e-4) : S(1e-12);
  for (const double scale : {1e-20, 1e-14, 1e14, 1e20}) {
    AffineSensor sensor = balcal_test::ideal_sensor();
    sensor.model.K *= scale;
    const auto r = balcal::calibrate(d, balcal_test::readings_of(d, sensor).span());
    INFO("scale " << scale << ", status " << balcal::to_string(r.status) << ", figure "
                  << r.figure);
    REQUIRE(r.ok());
    for (int g = 0; g < r.correction->group_count(); ++g) {
      CHECK(r.correction->group_relative_det(g) == Approx(unit.group_relative_det(g)).epsilon(tol));
      CHECK(r.correction->group_condition(g) == Approx(unit.group_condition(g)).epsilon(tol));
    }
    // C absorbs the scale: applied to a scaled reading it gives the unit-sensor result.
    const Vector3<S> g_true = balcal::gravity_vector_deg(S(3), S(40));
    const Vector3<S> g = r.correction->apply(sensor.reading<S>(g_true));
    CHECK((g - g_true).norm() < S(100) * std::numeric_limits<S>::epsilon());
  }
}

TEMPLATE_TEST_CASE("degenerate designs fail with a status, never a NaN matrix",
                   "[correction][failure]", float, double) {
  using S = TestType;
  const S ic = S(1.206);
  const AffineSensor ideal = balcal_test::ideal_sensor();
  const S nan = std::numeric_limits<S>::quiet_NaN();

  SECTION("repeated positions: singular group, named") {
    for (const int repeats : {2, 3}) {
      Design<S> d = balcal::eabc_mean_design(ic);
      d.positions[7] = d.positions[6];
      if (repeats == 3) d.positions[8] = d.positions[6];
      const auto rd = balcal_test::readings_of(d, ideal);
      const auto r = balcal::calibrate(d, rd.span());
      INFO(repeats << " equal positions in group 2, figure " << r.figure);
      CHECK(r.status == CalibrationStatus::singular_group);
      CHECK(r.group == 2);
      CHECK(r.position == -1);
      CHECK(r.figure < std::numeric_limits<S>::epsilon());
      CHECK_FALSE(r.correction.has_value());
    }
    Design<S> bc = balcal::bc_design(ic);
    bc.positions[2] = bc.positions[0];
    const auto r = balcal::calibrate(bc, balcal_test::readings_of(bc, ideal).span());
    CHECK(r.status == CalibrationStatus::singular_group);
    CHECK(r.group == 0);
    CHECK_FALSE(r.correction.has_value());
  }

  SECTION("all positions at I = 0") {
    for (const Design<S>& d : {balcal::bc_design(S(0)), balcal::abc_design(S(0)),
                               balcal::eabc_mean_design(S(0)), balcal::eabc_design(S(0))}) {
      const auto r = balcal::calibrate(d, balcal_test::readings_of(d, ideal).span());
      INFO(d.name);
      CHECK(r.status == CalibrationStatus::singular_group);
      CHECK(r.group == 0);
      CHECK(r.figure == S(0));
      CHECK_FALSE(r.correction.has_value());
    }
    const Design<S> ls = balcal::ls_design(S(0));
    const auto r = balcal::calibrate(ls, balcal_test::readings_of(ls, ideal).span());
    CHECK(r.status == CalibrationStatus::ill_conditioned_group);
    CHECK(r.group == -1);
    CHECK_FALSE(r.figure <= CalibrationLimits<S>{}.max_condition);
    CHECK_FALSE(r.correction.has_value());
  }

  SECTION("a non-finite reading is named by position") {
    for (const Design<S>& d :
         {balcal::eabc_mean_design(ic), balcal::ls_design(ic), balcal::tc_design<S>()}) {
      for (const S bad : {nan, std::numeric_limits<S>::infinity()}) {
        auto rd = balcal_test::readings_of(d, ideal);
        const int pos = d.position_count - 1;
        rd.values[pos].y() = bad;
        const auto r = balcal::calibrate(d, rd.span());
        INFO(d.name << ", bad value " << bad);
        CHECK(r.status == CalibrationStatus::non_finite_reading);
        CHECK(r.position == pos);
        CHECK(r.group == -1);
        CHECK_FALSE(r.correction.has_value());
      }
    }
  }

  SECTION("wrong reading count") {
    const Design<S> d = balcal::eabc_mean_design(ic);
    const auto rd = balcal_test::readings_of(d, ideal);
    for (const int n : {0, 3, 11}) {
      const auto r = balcal::calibrate<S>(d, std::span<const Vector3<S>>(rd.values.data(), n));
      CHECK(r.status == CalibrationStatus::reading_count_mismatch);
      CHECK_FALSE(r.correction.has_value());
    }
    const auto r = balcal::calibrate<S>(d, std::span<const Vector3<S>>(rd.values.data(), 13));
    CHECK(r.status == CalibrationStatus::reading_count_mismatch);
  }

  SECTION("a group index out of range is an invalid design") {
    Design<S> d = balcal::abc_design(ic);
    d.groups[3] = {3, 0, 4};
    const auto r = balcal::calibrate(d, balcal_test::readings_of(d, ideal).span());
    CHECK(r.status == CalibrationStatus::invalid_design);
    CHECK(r.group == 3);
    CHECK_FALSE(r.correction.has_value());
    Design<S> no_groups = balcal::abc_design(ic);
    no_groups.group_count = 0;
    CHECK(balcal::calibrate(no_groups, balcal_test::readings_of(no_groups, ideal).span()).status ==
          CalibrationStatus::invalid_design);
  }

  SECTION("ill-conditioned: a tiny max_condition, the figure is the condition number") {
    CalibrationLimits<S> strict;
    strict.max_condition = S(10);
    for (const Design<S>& d :
         {balcal::eabc_mean_design(ic), balcal::abc_design(ic), balcal::bc_design(ic)}) {
      const Correction<S> good = calibrated(d, ideal);
      const auto r = balcal::calibrate(d, balcal_test::readings_of(d, ideal).span(), strict);
      INFO(d.name << ": figure " << r.figure << ", group 0 condition " << good.group_condition(0));
      CHECK(r.status == CalibrationStatus::ill_conditioned_group);
      CHECK(r.group == 0);
      CHECK(r.figure == good.group_condition(0));
      CHECK(r.figure > S(10));
      CHECK_FALSE(r.correction.has_value());
    }
    const Design<S> ls = balcal::ls_design(ic);
    const Correction<S> good = calibrated(ls, ideal);
    const auto r = balcal::calibrate(ls, balcal_test::readings_of(ls, ideal).span(), strict);
    CHECK(r.status == CalibrationStatus::ill_conditioned_group);
    CHECK(r.group == -1);
    CHECK(r.figure == good.condition());
    CHECK_FALSE(r.correction.has_value());
    // Just above and below the figure.
    strict.max_condition = good.condition() * S(1.001);
    CHECK(balcal::calibrate(ls, balcal_test::readings_of(ls, ideal).span(), strict).ok());
    strict.max_condition = good.condition() * S(0.999);
    CHECK_FALSE(balcal::calibrate(ls, balcal_test::readings_of(ls, ideal).span(), strict).ok());
  }

  SECTION("checks switched off by the caller: a singular matrix is still rejected") {
    // Found by fuzz_core: max_condition = inf let an infinite condition number through as ok.
    CalibrationLimits<S> lax;
    lax.max_condition = std::numeric_limits<S>::infinity();
    lax.min_relative_det = -std::numeric_limits<S>::infinity();
    Design<S> d = balcal::eabc_mean_design(ic);
    d.positions[7] = d.positions[6];
    const auto r = balcal::calibrate(d, balcal_test::readings_of(d, ideal).span(), lax);
    INFO("figure " << r.figure);
    CHECK(r.status == CalibrationStatus::ill_conditioned_group);
    CHECK(r.group == 2);
    CHECK(r.figure == std::numeric_limits<S>::infinity());
    CHECK_FALSE(r.correction.has_value());
    const Design<S> ls = balcal::ls_design(S(0));
    const auto r_ls = balcal::calibrate(ls, balcal_test::readings_of(ls, ideal).span(), lax);
    CHECK(r_ls.status == CalibrationStatus::ill_conditioned_group);
    CHECK_FALSE(r_ls.correction.has_value());
    // A well-posed design still calibrates with the checks off ...
    const Design<S> good = balcal::eabc_mean_design(ic);
    CHECK(balcal::calibrate(good, balcal_test::readings_of(good, ideal).span(), lax).ok());
    // ... and a NaN limit accepts nothing: the first group fails with its own figure.
    lax.max_condition = nan;
    const auto r_nan = balcal::calibrate(good, balcal_test::readings_of(good, ideal).span(), lax);
    CHECK(r_nan.status == CalibrationStatus::ill_conditioned_group);
    CHECK(r_nan.group == 0);
    CHECK(std::isfinite(r_nan.figure));
  }

  SECTION("a large min_relative_det: singular group, the figure is the relative determinant") {
    CalibrationLimits<S> strict;
    strict.min_relative_det = S(0.5);
    const Design<S> d = balcal::eabc_mean_design(ic);
    const Correction<S> good = calibrated(d, ideal);
    const auto r = balcal::calibrate(d, balcal_test::readings_of(d, ideal).span(), strict);
    CHECK(r.status == CalibrationStatus::singular_group);
    CHECK(r.group == 0);
    CHECK(r.figure == good.group_relative_det(0));
    CHECK_FALSE(r.correction.has_value());
  }

  CHECK(std::string(balcal::to_string(CalibrationStatus::singular_group)) == "singular group");
  CHECK(std::string(balcal::to_string(CalibrationStatus::ill_conditioned_group)) ==
        "ill-conditioned group");
  CHECK(std::string(balcal::to_string(CalibrationStatus::missing_reading)) == "missing reading");
}

TEMPLATE_TEST_CASE("ReadingAverager: means of 4 readings, missing positions named",
                   "[correction][averager]", float, double) {
  using S = TestType;
  const S ic = S(0.612);
  const Design<S> d = balcal::eabc_mean_design(ic);
  const auto ideal = balcal_test::readings_of(d, balcal_test::ideal_sensor());

  SECTION("averages") {
    balcal::ReadingAverager<S> avg;
    // Four readings per position whose mean is the ideal reading: ±δ and ±2δ on each axis.
    const std::array<S, 4> offsets = {S(1e-4), S(-1e-4), S(2e-4), S(-2e-4)};
    for (int i = 0; i < d.position_count; ++i) {
      for (int k = 0; k < 4; ++k) {
        const Vector3<S> noise(offsets[k], offsets[(k + 1) % 4], offsets[(k + 2) % 4]);
        CHECK(avg.add(i, Vector3<S>(ideal.values[i] + noise)));
      }
    }
    for (int i = 0; i < d.position_count; ++i) {
      CHECK(avg.count(i) == 4);
      CHECK(balcal_test::max_abs_diff(avg.mean(i), ideal.values[i]) <=
            S(4) * std::numeric_limits<S>::epsilon());
    }
    const auto r = avg.calibrate(d);
    REQUIRE(r.ok());
    // The same as calibrating from the means directly.
    std::vector<Vector3<S>> means;
    for (int i = 0; i < d.position_count; ++i) means.push_back(avg.mean(i));
    const auto direct = balcal::calibrate<S>(d, std::span<const Vector3<S>>(means));
    REQUIRE(direct.ok());
    CHECK(r.correction->matrix() == direct.correction->matrix());

    // A hand-computed mean, exact in both scalars.
    balcal::ReadingAverager<S> small;
    small.add(5, Vector3<S>(S(1), S(2), S(3)));
    small.add(5, Vector3<S>(S(2), S(3), S(4)));
    small.add(5, Vector3<S>(S(4), S(5), S(6)));
    small.add(5, Vector3<S>(S(5), S(6), S(8.5)));
    CHECK(small.count(5) == 4);
    CHECK(small.count(4) == 0);
    CHECK(small.mean(5) == Vector3<S>(S(3), S(4), S(5.375)));
    CHECK_FALSE(small.add(-1, Vector3<S>::Ones()));
    CHECK_FALSE(small.add(balcal::max_design_positions, Vector3<S>::Ones()));
    CHECK(small.add(balcal::max_design_positions - 1, Vector3<S>::Ones()));
  }

  SECTION("missing positions") {
    balcal::ReadingAverager<S> avg;
    for (int i = 0; i < d.position_count; ++i) {
      if (i == 3 || i == 7) continue;
      for (int k = 0; k < 4; ++k) avg.add(i, ideal.values[i]);
    }
    const auto r = avg.calibrate(d);
    CHECK(r.status == CalibrationStatus::missing_reading);
    CHECK(r.position == 3);
    CHECK(r.group == -1);
    CHECK_FALSE(r.correction.has_value());
    for (int k = 0; k < 4; ++k) avg.add(3, ideal.values[3]);
    const auto r7 = avg.calibrate(d);
    CHECK(r7.status == CalibrationStatus::missing_reading);
    CHECK(r7.position == 7);
    avg.add(7, ideal.values[7]);
    CHECK(avg.calibrate(d).ok());
    // An empty averager and an empty design.
    CHECK(balcal::ReadingAverager<S>().calibrate(d).position == 0);
    CHECK(avg.calibrate(balcal::equiangular_design(ic, 10, S(0.5), 3)).status ==
          CalibrationStatus::invalid_design);
  }
}

namespace {

/// A random orthogonal matrix (Q of the QR of a matrix of uniform entries).
Eigen::Matrix3d random_orthogonal(std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m(i) = u(gen);
  return Eigen::HouseholderQR<Eigen::Matrix3d>(m).householderQ();
}

}  // namespace

TEMPLATE_TEST_CASE("condition number: the closed form agrees with the SVD to 1e-9",
                   "[correction][condition]", float, double) {
  // calibrate()'s condition check: σ₁·σ_max(adj S)/|det S| from two closed-form eigenvalues,
  // computed in double; the Jacobi SVD where it declines (correction.hpp).
  using S = TestType;
  using balcal::detail::condition_number;
  using balcal::detail::condition_number_closed_form;
  using balcal::detail::condition_number_svd;
  std::mt19937_64 gen(20261213);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int answered = 0;
  int declined = 0;
  const auto check = [&](const Matrix3<S>& m) {
    const double exact = condition_number_svd<double>(m.template cast<double>());
    const double fast = condition_number_closed_form(m);
    const S used = condition_number(m);
    INFO("matrix\n" << m << "\nSVD " << exact << ", closed form " << fast);
    if (std::isnan(fast)) {
      ++declined;
      CHECK(((std::isnan(used) && std::isnan(condition_number_svd(m))) ||
             used == condition_number_svd(m)));
    } else {
      ++answered;
      CHECK(fast <= balcal::detail::closed_form_max_condition);
      CHECK(std::abs(fast - exact) <= 1e-9 * exact);
      CHECK(used == static_cast<S>(fast));
    }
  };
  const double scales[] = {1e-20, 1e-14, 1e-7, 1, 3.7e6, 1e14, 1e20};

  SECTION("random matrices, every scale") {
    for (int t = 0; t < 2000; ++t) {
      Eigen::Matrix3d m;
      for (int i = 0; i < 9; ++i) m(i) = u(gen);
      for (const double scale : scales) check(Matrix3<S>((scale * m).cast<S>()));
    }
    CHECK(answered > 0.98 * (answered + declined));
  }
  SECTION("prescribed singular values: near-singular, clustered, every scale") {
    const double small[] = {0.5, 1e-1, 1e-2, 1e-3, 1e-4, 3e-5, 1.05e-5, 9.5e-6, 1e-6, 1e-8};
    int near_bound_answered = 0;
    for (int t = 0; t < 40; ++t) {
      const Eigen::Matrix3d uo = random_orthogonal(gen);
      const Eigen::Matrix3d vo = random_orthogonal(gen);
      for (const double s3 : small) {
        // σ₂ from σ₃ (a double singular value at the bottom) to 1 (one at the top).
        for (const double s2 : {s3, s3 * (1 + 1e-6), std::sqrt(s3), 1 - 1e-7, 1.0}) {
          const Eigen::Matrix3d m = uo * Eigen::Vector3d(1, s2, s3).asDiagonal() * vo.transpose();
          for (const double scale : scales) {
            const Matrix3<S> scaled = (scale * m).cast<S>();
            check(scaled);
            if (s3 == 1.05e-5 && !std::isnan(condition_number_closed_form(scaled)))
              ++near_bound_answered;
          }
        }
      }
    }
    // Condition 9.5e4, just inside the bound: answered unless σ₂ is too close to σ₁ or σ₃.
    CHECK(near_bound_answered > 0);
    CHECK(answered > 0);
    CHECK(declined > 0);
  }
  SECTION("the calibration triplets of every method at every Ic, and LS's R") {
    for (const double ic : {0.612, 1.206, 3.006, 5.004, 30.0}) {
      for (const auto& method : all_methods<S>(static_cast<S>(ic))) {
        const auto readings =
            balcal_test::readings_of(method.design, balcal_test::random_affine_sensor(3, 5.0));
        for (const balcal::Triplet& t : method.design.group_span()) {
          Matrix3<S> m;
          for (int k = 0; k < 3; ++k) m.col(k) = readings.span()[static_cast<std::size_t>(t[k])];
          check(m);
        }
      }
    }
    CHECK(declined == 0);
  }
  SECTION("identity, orthogonal, singular, zero, huge and tiny") {
    check(Matrix3<S>::Identity());
    CHECK(condition_number<S>(Matrix3<S>::Identity()) == S(1));
    check(Matrix3<S>(random_orthogonal(gen).cast<S>()));
    Matrix3<S> singular;
    singular << 1, 2, 3, 4, 5, 9, 7, 8, 15;  // col 2 = col 0 + col 1
    check(singular);
    CHECK(std::isnan(condition_number_closed_form(singular)));
    CHECK(std::isnan(condition_number_closed_form(Matrix3<S>::Zero().eval())));
    CHECK(condition_number<S>(Matrix3<S>::Zero()) == std::numeric_limits<S>::infinity());
    const Matrix3<S> tiny = Matrix3<S>::Identity() * std::numeric_limits<S>::denorm_min();
    const Matrix3<S> huge = Matrix3<S>::Identity() * std::numeric_limits<S>::max();
    check(tiny);
    check(huge);
  }
}

namespace {

template <class S>
bool same_correction(const Correction<S>& a, const Correction<S>& b) {
  const auto same_bits = [](const auto& x, const auto& y) {
    return std::memcmp(&x, &y, sizeof x) == 0;
  };
  if (a.rule() != b.rule() || a.group_count() != b.group_count()) return false;
  if (!same_bits(a.matrix(), b.matrix()) || !same_bits(a.condition(), b.condition())) return false;
  if (!same_bits(a.sector_origin_deg(), b.sector_origin_deg())) return false;
  if (!same_bits(a.blend_half_width_deg(), b.blend_half_width_deg())) return false;
  for (int g = 0; g < a.group_count(); ++g) {
    if (!same_bits(a.group_matrix(g), b.group_matrix(g)) ||
        !same_bits(a.group_condition(g), b.group_condition(g)) ||
        !same_bits(a.group_relative_det(g), b.group_relative_det(g))) {
      return false;
    }
  }
  return true;
}

}  // namespace

TEMPLATE_TEST_CASE("PreparedDesign and with_rule_of: calibrate() bit for bit", "[correction]",
                   float, double) {
  using S = TestType;
  for (const double ic : {0.612, 1.206, 5.004}) {
    for (const unsigned seed : {1u, 2u, 3u}) {
      const AffineSensor sensor = balcal_test::random_affine_sensor(seed, 5.0);
      for (const auto& method : all_methods<S>(static_cast<S>(ic))) {
        INFO(method.name << " at Ic = " << ic << ", sensor " << seed);
        const auto readings = balcal_test::readings_of(method.design, sensor);
        const auto direct = balcal::calibrate(method.design, readings.span());
        const balcal::PreparedDesign<S> prepared(method.design);
        const auto again = balcal::calibrate(prepared, readings.span());
        REQUIRE(direct.ok());
        REQUIRE(again.ok());
        CHECK(same_correction(*direct.correction, *again.correction));
        // The mean ↔ sector twin.
        Design<S> twin = method.design;
        if (twin.rule == CombineRule::least_squares) {
          CHECK_FALSE(direct.correction->with_rule_of(twin).has_value());
          continue;
        }
        twin.rule = twin.rule == CombineRule::mean ? CombineRule::sector : CombineRule::mean;
        const auto twin_direct = balcal::calibrate(twin, readings.span());
        REQUIRE(twin_direct.ok());
        const auto shared = direct.correction->with_rule_of(twin);
        REQUIRE(shared.has_value());
        CHECK(shared->rule() == twin.rule);
        CHECK(same_correction(*twin_direct.correction, *shared));
      }
    }
  }
  // EABC-mean, EABC and EABC-blend, the Monte Carlo's twins.
  const S ic = S(1.206);
  const auto readings = balcal_test::readings_of(balcal::eabc_mean_design(ic),
                                                 balcal_test::random_affine_sensor(9, 5.0));
  const auto mean = balcal::calibrate(balcal::eabc_mean_design(ic), readings.span());
  const auto sector = balcal::calibrate(balcal::eabc_design(ic), readings.span());
  REQUIRE(mean.ok());
  REQUIRE(sector.ok());
  const auto shared = mean.correction->with_rule_of(balcal::eabc_design(ic));
  REQUIRE(shared.has_value());
  CHECK(same_correction(*sector.correction, *shared));
  const auto blend = balcal::calibrate(balcal::eabc_blend_design(ic), readings.span());
  REQUIRE(blend.ok());
  const auto shared_blend = mean.correction->with_rule_of(balcal::eabc_blend_design(ic));
  REQUIRE(shared_blend.has_value());
  CHECK(same_correction(*blend.correction, *shared_blend));
  CHECK(shared_blend->blend_half_width_deg() == S(balcal::eabc_blend_half_width_deg));
  Design<S> bad_band = balcal::eabc_blend_design(ic);
  bad_band.blend_half_width_deg = S(50);
  CHECK_FALSE(mean.correction->with_rule_of(bad_band).has_value());
  CHECK_FALSE(mean.correction->with_rule_of(balcal::ls_design(ic)).has_value());
  CHECK_FALSE(mean.correction->with_rule_of(balcal::bc_design(ic)).has_value());  // 1 group
  // An empty prepared design is an invalid design.
  CHECK(balcal::calibrate(balcal::PreparedDesign<S>(), readings.span()).status ==
        CalibrationStatus::invalid_design);
}
