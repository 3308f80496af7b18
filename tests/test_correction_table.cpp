// Corrections from stored matrices (correction_from_matrices) and the table over inclination
// (CorrectionTable, solve(table, M)): bit-exact round trips of calibrate()'s corrections, the
// checks and their statuses, exactness at the calibration inclinations on an affine sensor, and
// the interpolation error between them against its closed form (docs/correction-table.md).

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>

#include "balcal/balcal.hpp"
#include "balcal/correction_table.hpp"
#include "core_test_support.hpp"
#include "table_test_support.hpp"

namespace {

using balcal::CalibrationStatus;
using balcal::CombineRule;
using balcal::Matrix3;
using balcal::TableRange;
using balcal::TableStatus;
using balcal::Vector3;
using balcal_test::AffineSensor;
using balcal_test::Tol;

template <class S>
bool same_bits(const Matrix3<S>& a, const Matrix3<S>& b) {
  for (int i = 0; i < 9; ++i) {
    if (!(a.data()[i] == b.data()[i]) || std::signbit(a.data()[i]) != std::signbit(b.data()[i]))
      return false;
  }
  return true;
}

template <class S>
bool same_correction(const balcal::Correction<S>& a, const balcal::Correction<S>& b) {
  if (a.rule() != b.rule() || a.group_count() != b.group_count() ||
      !(a.sector_origin_deg() == b.sector_origin_deg()) ||
      !(a.blend_half_width_deg() == b.blend_half_width_deg()) ||
      !(a.condition() == b.condition()) || !same_bits(a.matrix(), b.matrix()))
    return false;
  for (int g = 0; g < a.group_count(); ++g) {
    if (!same_bits(a.group_matrix(g), b.group_matrix(g)) ||
        !(a.group_condition(g) == b.group_condition(g)) ||
        !(a.group_relative_det(g) == b.group_relative_det(g)))
      return false;
  }
  return true;
}

using balcal_test::calibrated;

/// A sensor with large bias (tens of mg), so that the interpolation error between sets is far
/// above the rounding of the solve, in float too.
AffineSensor biased_sensor(double scale) {
  AffineSensor s = balcal_test::random_affine_sensor(7, scale);
  s.model.b = scale * Eigen::Vector3d(0.04, -0.03, 0.02);
  return s;
}

// Calibration inclinations: the sample's sets and a wide gap up to 30° (large interpolation
// error in the middle of it).
constexpr std::array<double, 5> kSets{0.612, 1.998, 3.006, 5.004, 30.0};

template <class S, int N>
balcal::CorrectionTable<S, N> table_of(int which, const AffineSensor& sensor) {
  balcal::CorrectionTable<S, N> t;
  for (const double ic : {kSets[3], kSets[0], kSets[4], kSets[2], kSets[1]}) {  // any order
    const S ic_s = static_cast<S>(ic);
    REQUIRE(t.add(ic_s, calibrated<S>(balcal_test::table_design<S>(which, ic_s), sensor)) ==
            TableStatus::ok);
  }
  return t;
}

/// The closed form of docs/correction-table.md: for M = K·g + b and corrections exact
/// at their own inclinations, the table interpolated at J corrects the reading of g (at I) to
/// G = g − δφ·(g_z + u_z)·u, with u = K⁻¹·b, φ(I) = sec I/(1 + u_z·sec I) and δφ the linear
/// interpolant of φ between the neighbouring sets at J minus φ(I).
Eigen::Vector3d predicted_corrected(const AffineSensor& sensor, double i_deg, double t_deg,
                                    double j_deg) {
  const Eigen::Vector3d u = sensor.model.K.inverse() * sensor.model.b;
  const auto phi = [&](double deg) {
    const double sec = 1.0 / std::cos(balcal::deg_to_rad(deg));
    return sec / (1.0 + u.z() * sec);
  };
  std::size_t k = 0;
  while (k + 2 < kSets.size() && kSets[k + 1] <= j_deg) ++k;
  const double w = std::clamp((j_deg - kSets[k]) / (kSets[k + 1] - kSets[k]), 0.0, 1.0);
  const double phi_table = (1 - w) * phi(kSets[k]) + w * phi(kSets[k + 1]);
  const Eigen::Vector3d g = balcal::gravity_vector_deg(i_deg, t_deg);
  return g - (phi_table - phi(i_deg)) * (g.z() + u.z()) * u;
}

}  // namespace

TEMPLATE_TEST_CASE("correction_from_matrices gives calibrate()'s corrections back bit for bit",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = balcal_test::random_affine_sensor(3, 2.5);
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    const balcal::Correction<S> c =
        calibrated<S>(balcal_test::table_design<S>(which, S(1.2)), sensor);
    INFO("design " << which);
    const auto back = balcal::correction_from_matrices(balcal::detail::stored_matrices_of(c));
    REQUIRE(back.ok());
    CHECK(same_correction(*back.correction, c));
  }
  const balcal::Correction<S> tc = calibrated<S>(balcal::tc_design<S>(), sensor);
  const auto back = balcal::correction_from_matrices(balcal::detail::stored_matrices_of(tc));
  REQUIRE(back.ok());
  CHECK(same_correction(*back.correction, tc));
}

TEMPLATE_TEST_CASE("correction_from_matrices: the blend band travels with the matrices",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = balcal_test::random_affine_sensor(5, 2.5);
  const balcal::Correction<S> c = calibrated<S>(balcal::eabc_blend_design<S>(S(1.2)), sensor);
  balcal::StoredMatrices<S> s = balcal::detail::stored_matrices_of(c);
  CHECK(s.blend_half_width_deg == S(8));
  const auto back = balcal::correction_from_matrices(s);
  REQUIRE(back.ok());
  // In a band (2° from the 90° edge) the blend mixes two quadrant matrices: the same result.
  const Vector3<S> m = c.matrix().inverse() * balcal::gravity_vector_deg(S(1.2), S(88));
  CHECK(back.correction->weights_of(m).neighbour_weight > S(0));
  CHECK((back.correction->apply(m).array() == c.apply(m).array()).all());
  // A band outside (0, 45°) for four sectors is refused, as calibrate refuses it.
  for (const S bad : {S(0), S(-1), S(45), std::numeric_limits<S>::quiet_NaN()}) {
    s.blend_half_width_deg = bad;
    const auto r = balcal::correction_from_matrices(s);
    CHECK(r.status == balcal::CalibrationStatus::invalid_design);
  }
}

TEMPLATE_TEST_CASE("correction_from_matrices without figures takes the matrices' own",
                   "[correction_table]", float, double) {
  using S = TestType;
  balcal::StoredMatrices<S> s;
  s.rule = CombineRule::sector;
  s.group_count = 2;
  s.groups[0] = Matrix3<S>::Identity();
  s.groups[1] = Vector3<S>(S(1), S(2), S(4)).asDiagonal();
  s.sector_origin_deg = S(10);
  const auto r = balcal::correction_from_matrices(s);
  REQUIRE(r.ok());
  const balcal::Correction<S>& c = *r.correction;
  CHECK(c.rule() == CombineRule::sector);
  CHECK(c.sector_origin_deg() == S(10));
  CHECK(c.group_condition(0) == Approx(1.0));
  CHECK(c.group_condition(1) == Approx(4.0));
  CHECK(c.group_relative_det(1) == Approx(1.0));
  CHECK(c.condition() == Approx(4.0));
  CHECK(same_bits<S>(c.matrix(), Vector3<S>(S(1), S(1.5), S(2.5)).asDiagonal()));
  // Toolface 100° (origin 10°, width 180°): group 0; toolface 200°: group 1.
  const Vector3<S> m1 = balcal::gravity_vector_deg<S>(S(5), S(100));
  CHECK(c.sector_of(m1) == 0);
}

TEMPLATE_TEST_CASE("correction_from_matrices refuses what calibrate would not return",
                   "[correction_table]", float, double) {
  using S = TestType;
  constexpr S nan = std::numeric_limits<S>::quiet_NaN();
  constexpr S inf = std::numeric_limits<S>::infinity();
  const auto with = [](auto edit) {
    balcal::StoredMatrices<S> s;
    s.rule = CombineRule::mean;
    s.group_count = 3;
    for (int g = 0; g < 3; ++g) s.groups[g] = Matrix3<S>::Identity();
    edit(s);
    return balcal::correction_from_matrices(s);
  };
  auto r = with([](auto&) {});
  CHECK(r.ok());

  r = with([](auto& s) { s.group_count = 0; });
  CHECK(r.status == CalibrationStatus::invalid_design);
  r = with([](auto& s) { s.group_count = balcal::max_design_groups + 1; });
  CHECK(r.status == CalibrationStatus::invalid_design);
  r = with([](auto& s) { s.rule = CombineRule::least_squares; });  // LS has no groups
  CHECK(r.status == CalibrationStatus::invalid_design);

  r = with([&](auto& s) { s.groups[1](2, 0) = nan; });
  CHECK(r.status == CalibrationStatus::non_finite_matrix);
  CHECK(r.group == 1);
  CHECK_FALSE(r.correction);
  r = with([&](auto& s) { s.groups[2](0, 0) = inf; });
  CHECK(r.status == CalibrationStatus::non_finite_matrix);
  CHECK(r.group == 2);

  r = with([](auto& s) { s.groups[0].col(1) = s.groups[0].col(0); });  // dependent columns
  CHECK(r.status == CalibrationStatus::singular_group);
  CHECK(r.group == 0);
  CHECK(r.figure == S(0));

  // Conditioned beyond 0.01/ε (4.5e13 in double, 8.4e4 in float), determinant still above ε.
  const S small = std::is_same_v<S, float> ? S(1e-6) : S(1e-14);
  r = with([&](auto& s) { s.groups[1](2, 2) = small; });
  CHECK(r.status == CalibrationStatus::ill_conditioned_group);
  CHECK(r.group == 1);
  CHECK(r.figure == Approx(1 / small).epsilon(1e-6));

  // Stored figures are checked like calibrate()'s.
  const auto with_figures = [&](S cond, S det) {
    return with([&](auto& s) {
      s.has_figures = true;
      for (int g = 0; g < 3; ++g) {
        s.group_condition[g] = S(1482);
        s.group_relative_det[g] = S(1.53e-5);
      }
      s.group_condition[2] = cond;
      s.group_relative_det[2] = det;
    });
  };
  r = with_figures(S(1482), S(1.53e-5));
  REQUIRE(r.ok());
  CHECK(r.correction->group_condition(0) == S(1482));
  CHECK(r.correction->condition() == S(1482));
  r = with_figures(inf, S(1.53e-5));
  CHECK(r.status == CalibrationStatus::ill_conditioned_group);
  CHECK(r.group == 2);
  r = with_figures(nan, S(1.53e-5));
  CHECK(r.status == CalibrationStatus::ill_conditioned_group);
  r = with_figures(S(1482), S(0));
  CHECK(r.status == CalibrationStatus::singular_group);
  CHECK(r.group == 2);

  // Least squares: the matrix itself and the stored condition of S.
  balcal::StoredMatrices<S> ls;
  ls.rule = CombineRule::least_squares;
  ls.matrix(1, 1) = nan;
  CHECK(balcal::correction_from_matrices(ls).status == CalibrationStatus::non_finite_matrix);
  ls.matrix = Matrix3<S>::Identity();
  ls.has_figures = true;
  ls.condition = inf;
  CHECK(balcal::correction_from_matrices(ls).status == CalibrationStatus::ill_conditioned_group);
  ls.condition = S(20);
  const auto ok = balcal::correction_from_matrices(ls);
  REQUIRE(ok.ok());
  CHECK(ok.correction->condition() == S(20));
}

TEMPLATE_TEST_CASE("CorrectionTable::add keeps the sets sorted and refuses mismatches",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = balcal_test::random_affine_sensor(5, 1.0);
  const auto eabc = [&](S ic) { return calibrated<S>(balcal::eabc_mean_design<S>(ic), sensor); };
  balcal::CorrectionTable<S, 3> t;
  CHECK(t.empty());
  CHECK(t.at(S(1)).range == TableRange::empty);
  CHECK(t.add(S(3), eabc(S(3))) == TableStatus::ok);
  CHECK(t.add(S(1), eabc(S(1))) == TableStatus::ok);
  CHECK(t.add(S(1), eabc(S(1))) == TableStatus::duplicate_inclination);
  CHECK(t.add(std::numeric_limits<S>::quiet_NaN(), eabc(S(1))) ==
        TableStatus::non_finite_inclination);
  CHECK(t.add(S(2), calibrated<S>(balcal::eabc_design<S>(S(2)), sensor)) ==
        TableStatus::mismatched_correction);
  CHECK(t.add(S(2), calibrated<S>(balcal::abc_design<S>(S(2)), sensor)) ==
        TableStatus::ok);  // same rule (mean) and group count (4)
  CHECK(t.add(S(4), eabc(S(4))) == TableStatus::full);
  REQUIRE(t.size() == 3);
  CHECK(t.inclination_deg(0) == S(1));
  CHECK(t.inclination_deg(1) == S(2));
  CHECK(t.inclination_deg(2) == S(3));
  CHECK(t.mid_inclination_deg() == S(2));
  CHECK(same_correction(t.correction(0), eabc(S(1))));
}

TEMPLATE_TEST_CASE("the table at a set's inclination is that set's correction bit for bit",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = biased_sensor(2.5);
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    INFO("design " << which);
    const auto t = table_of<S, 8>(which, sensor);
    for (int k = 0; k < t.size(); ++k) {
      const auto c = t.at(t.inclination_deg(k));
      CHECK(c.range == TableRange::inside);
      CHECK(c.weight == S(0));
      CHECK(same_correction(c.correction, t.correction(k)));
    }
    const auto below = t.at(S(0.1));
    CHECK(below.range == TableRange::clamped_below);
    CHECK(same_correction(below.correction, t.correction(0)));
    const auto above = t.at(S(45));
    CHECK(above.range == TableRange::clamped_above);
    CHECK(same_correction(above.correction, t.correction(t.size() - 1)));
    CHECK(t.at(std::numeric_limits<S>::quiet_NaN()).range == TableRange::clamped_below);
  }
}

TEMPLATE_TEST_CASE("solve(table, M) is exact at every calibration inclination (affine sensor)",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = biased_sensor(2.5);
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    const auto t = table_of<S, 8>(which, sensor);
    for (const double ic : kSets) {
      S worst_di = 0;
      S worst_dt = 0;
      for (int k = 0; k < 72; ++k) {
        const S tf = S(5) * static_cast<S>(k);  // quadrant boundaries 0°, 90°, … included
        const Vector3<S> m = sensor.reading_deg<S>(static_cast<S>(ic), tf);
        const balcal::TableAttitude<S> a = balcal::solve(t, m);
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        INFO("last step " << a.last_step_deg << " deg after " << a.passes << " passes, I "
                          << a.inclination_deg);
        CHECK(a.converged);
        // At the end sets the solved I may round to just outside the table (the same matrices).
        if (ic != kSets.front() && ic != kSets.back()) CHECK(a.range == TableRange::inside);
        worst_di = std::max(worst_di, std::abs(a.inclination_deg - static_cast<S>(ic)));
        worst_dt = std::max(worst_dt, std::abs(balcal::toolface_error_deg(a.toolface_deg, tf)));
      }
      INFO("design " << which << " at " << ic << " deg: dI " << worst_di << ", dT " << worst_dt);
      // Float: the interpolation point is the solved I, off by float's rounding (~1e-6°), which
      // moves the matrices by that fraction of a set spacing.
      const S tol = std::is_same_v<S, float> ? S(5e-4) : S(1e-9);
      CHECK(worst_di <= tol);
      CHECK(worst_dt <= tol);
    }
  }
}

TEMPLATE_TEST_CASE("between the sets the table's error is the closed form's (affine sensor)",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = biased_sensor(2.5);
  double largest_error = 0;
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    const auto t = table_of<S, 8>(which, sensor);
    for (const double i_deg : {0.9, 1.6, 2.5, 4.0, 12.0, 17.5, 25.0}) {
      for (const double t_deg : {0.0, 37.0, 90.0, 181.0, 270.0, 300.0}) {
        const Vector3<S> m = sensor.reading_deg<S>(static_cast<S>(i_deg), static_cast<S>(t_deg));
        // At a fixed interpolation point J (here the true I and a point 1° off).
        for (const double j_deg : {i_deg, i_deg + 1.0}) {
          const auto c = t.at(static_cast<S>(j_deg));
          const Eigen::Vector3d got = c.correction.apply(m).template cast<double>() / 1.0;
          const Eigen::Vector3d want = predicted_corrected(sensor, i_deg, t_deg, j_deg);
          INFO("design " << which << ", I " << i_deg << ", T " << t_deg << ", J " << j_deg);
          // Double: rounding of C·M and of the calibrations (cond ~ 1e3). Float: 2e-6 of |G|.
          CHECK((got - want).norm() <= (std::is_same_v<S, float> ? 2e-6 : 1e-12));
          largest_error =
              std::max(largest_error, (want - balcal::gravity_vector_deg(i_deg, t_deg)).norm());
        }
        // solve(): the attitude of the closed form at its own last interpolation point.
        const balcal::TableAttitude<S> a = balcal::solve(t, m);
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        CHECK(a.converged);
        const auto want = balcal::solve_attitude_deg(
            predicted_corrected(sensor, i_deg, t_deg, static_cast<double>(a.interpolated_at_deg)));
        const S tol = std::is_same_v<S, float> ? S(5e-4) : S(1e-9);
        CHECK(std::abs(a.inclination_deg - static_cast<S>(want.inclination_deg)) <= tol);
        CHECK(std::abs(balcal::toolface_error_deg(a.toolface_deg,
                                                  static_cast<S>(want.toolface_deg))) <= tol);
      }
    }
  }
  // The test is not vacuous: the interpolation error is far above the tolerances (|δG| ~ 1e-3 g
  // in the 5°–30° gap).
  CHECK(largest_error > 1e-4);
}

TEMPLATE_TEST_CASE("solve(table, M): clamping, passes and degenerate readings",
                   "[correction_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = biased_sensor(1.0);
  const auto t = table_of<S, 8>(3, sensor);  // EABC sector rule

  const Vector3<S> low = sensor.reading_deg<S>(S(0.3), S(45));
  const balcal::TableAttitude<S> a = balcal::solve(t, low);
  CHECK(a.range == TableRange::clamped_below);
  const auto direct = balcal::solve_attitude_deg<S>(t.correction(0).apply(low));
  CHECK(a.inclination_deg == direct.inclination_deg);
  CHECK(a.toolface_deg == direct.toolface_deg);
  CHECK(balcal::solve(t, sensor.reading_deg<S>(S(40), S(10))).range == TableRange::clamped_above);

  // The iteration contracts: each pass's step is a small fraction of the one before.
  const Vector3<S> mid = sensor.reading_deg<S>(S(17.5), S(200));
  const auto p1 = balcal::solve(t, mid, 1);
  const auto p2 = balcal::solve(t, mid, 2);
  const auto p3 = balcal::solve(t, mid, 3);
  CHECK(p1.passes == 1);
  CHECK(p1.last_step_deg == S(0));
  CHECK(p1.interpolated_at_deg == t.mid_inclination_deg());
  CHECK(p2.interpolated_at_deg == p1.inclination_deg);
  CHECK(p3.interpolated_at_deg == p2.inclination_deg);
  if constexpr (std::is_same_v<S, double>) {
    CHECK(p2.last_step_deg > 1e-6);
    CHECK(p3.last_step_deg < 0.05 * p2.last_step_deg);
    CHECK_FALSE(p3.converged);
  }
  const auto full = balcal::solve(t, mid);
  CHECK(full.converged);
  CHECK(full.passes <= balcal::default_table_max_passes);
  CHECK(balcal::solve(t, mid, 0).passes == 1);

  const auto zero = balcal::solve(t, Vector3<S>(Vector3<S>::Zero()));
  CHECK(zero.status == balcal::AttitudeStatus::zero_vector);
  CHECK(zero.passes == 1);
  const auto bad = balcal::solve(t, Vector3<S>(S(0), std::numeric_limits<S>::quiet_NaN(), S(1)));
  CHECK(bad.status == balcal::AttitudeStatus::non_finite_input);
  CHECK(bad.passes == 1);
  CHECK_FALSE(bad.inclination_valid());
}
