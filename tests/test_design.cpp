// Calibration designs (positions, groups, rules, invalid parameters) and the EABC geometry the
// paper's error model rests on (its constants k1..k7, the 0.13397 triangle, the 14.9 ratio).

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "core_test_support.hpp"

using balcal::CalibrationStatus;
using balcal::CombineRule;
using balcal::Design;
using balcal::Matrix3;
using balcal::Position;
using balcal::Vector3;
using balcal_test::Tol;

namespace {

template <class S>
void check_positions(const Design<S>& d, S ic, std::initializer_list<double> toolfaces) {
  REQUIRE(d.position_count == static_cast<int>(toolfaces.size()));
  int i = 0;
  for (const double t : toolfaces) {
    INFO(d.name << " position " << i);
    CHECK(d.positions[i].inclination_deg == ic);
    CHECK(d.positions[i].toolface_deg == static_cast<S>(t));  // exact: (n + ½)·360/N
    ++i;
  }
}

template <class S>
void check_same_design(const Design<S>& a, const Design<S>& b) {
  REQUIRE(a.position_count == b.position_count);
  for (int i = 0; i < a.position_count; ++i) {
    CHECK(a.positions[i].inclination_deg == b.positions[i].inclination_deg);
    CHECK(a.positions[i].toolface_deg == b.positions[i].toolface_deg);
  }
  REQUIRE(a.group_count == b.group_count);
  for (int g = 0; g < a.group_count; ++g) CHECK(a.groups[g] == b.groups[g]);
  CHECK(a.rule == b.rule);
  CHECK(a.sector_origin_deg == b.sector_origin_deg);
}

/// Ideal S = W of group g: the columns g(I, T) of its three positions.
template <class S>
Matrix3<S> ideal_group_matrix(const Design<S>& d, int g) {
  Matrix3<S> w;
  for (int k = 0; k < 3; ++k) {
    const Position<S>& p = d.positions[d.groups[g][k]];
    w.col(k) = balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg);
  }
  return w;
}

/// Twice the signed area of the triangle of three toolfaces on the unit circle.
template <class S>
double twice_triangle_area(S t1, S t2, S t3) {
  const auto p = [](S t) {
    const balcal::SinCos<S> sc = balcal::sincos_deg(t);
    return std::array<double, 2>{double(sc.cos), double(sc.sin)};
  };
  const auto a = p(t1), b = p(t2), c = p(t3);
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

}  // namespace

TEMPLATE_TEST_CASE("fixed designs: positions, groups and rules", "[design]", float, double) {
  using S = TestType;
  const S ic = S(1.206);

  const Design<S> tc = balcal::tc_design<S>();
  CHECK(std::string(tc.name) == "TC");
  REQUIRE(tc.position_count == 3);
  CHECK(tc.positions[0].inclination_deg == S(90));
  CHECK(tc.positions[0].toolface_deg == S(0));
  CHECK(tc.positions[1].inclination_deg == S(90));
  CHECK(tc.positions[1].toolface_deg == S(90));
  CHECK(tc.positions[2].inclination_deg == S(0));
  CHECK(tc.group_count == 1);
  CHECK(tc.groups[0] == balcal::Triplet{0, 1, 2});
  CHECK(tc.rule == CombineRule::mean);

  const Design<S> bc = balcal::bc_design(ic);
  CHECK(std::string(bc.name) == "BC");
  check_positions(bc, ic, {45, 135, 225});
  CHECK(bc.group_count == 1);
  CHECK(bc.groups[0] == balcal::Triplet{0, 1, 2});
  CHECK(bc.rule == CombineRule::mean);

  const Design<S> abc = balcal::abc_design(ic);
  CHECK(std::string(abc.name) == "ABC");
  check_positions(abc, ic, {45, 135, 225, 315});
  REQUIRE(abc.group_count == 4);
  CHECK(abc.groups[0] == balcal::Triplet{0, 1, 2});
  CHECK(abc.groups[1] == balcal::Triplet{1, 2, 3});
  CHECK(abc.groups[2] == balcal::Triplet{2, 3, 0});
  CHECK(abc.groups[3] == balcal::Triplet{3, 0, 1});
  CHECK(abc.rule == CombineRule::mean);

  const Design<S> eabc = balcal::eabc_mean_design(ic);
  CHECK(std::string(eabc.name) == "EABC-mean");
  check_positions(eabc, ic, {15, 45, 75, 105, 135, 165, 195, 225, 255, 285, 315, 345});
  REQUIRE(eabc.group_count == 4);
  for (int q = 0; q < 4; ++q) CHECK(eabc.groups[q] == balcal::Triplet{3 * q, 3 * q + 1, 3 * q + 2});
  CHECK(eabc.rule == CombineRule::mean);
  CHECK(eabc.sector_origin_deg == S(0));

  const Design<S> sector = balcal::eabc_design(ic);
  CHECK(std::string(sector.name) == "EABC");
  CHECK(sector.rule == CombineRule::sector);
  CHECK(sector.sector_origin_deg == S(0));
  Design<S> sector_as_mean = sector;
  sector_as_mean.rule = CombineRule::mean;
  check_same_design(sector_as_mean, eabc);

  const Design<S> ls = balcal::ls_design(ic);
  CHECK(std::string(ls.name) == "LS");
  CHECK(ls.rule == CombineRule::least_squares);
  CHECK(ls.group_count == 0);
  check_positions(ls, ic, {15, 45, 75, 105, 135, 165, 195, 225, 255, 285, 315, 345});

  CHECK(std::string(balcal::to_string(CombineRule::mean)) == "mean");
  CHECK(std::string(balcal::to_string(CombineRule::sector)) == "sector");
  CHECK(std::string(balcal::to_string(CombineRule::least_squares)) == "least squares");
}

TEMPLATE_TEST_CASE("ls_design over a span keeps at most max_design_positions", "[design]", float,
                   double) {
  using S = TestType;
  std::vector<Position<S>> many;
  for (int i = 0; i < 80; ++i) many.push_back({S(2), S(4.5) * static_cast<S>(i)});
  const Design<S> d = balcal::ls_design<S>(std::span<const Position<S>>(many));
  CHECK(d.rule == CombineRule::least_squares);
  REQUIRE(d.position_count == balcal::max_design_positions);
  CHECK(d.positions[71].toolface_deg == S(4.5) * S(71));
  const Design<S> few = balcal::ls_design<S>(std::span<const Position<S>>(many.data(), 5));
  CHECK(few.position_count == 5);
  CHECK(few.positions[4].toolface_deg == S(18));
}

TEMPLATE_TEST_CASE("equiangular_design reproduces EABC and ABC positions", "[design]", float,
                   double) {
  using S = TestType;
  for (const S ic : {S(0.612), S(1.206), S(5.004)}) {
    INFO("Ic = " << ic);
    const Design<S> e = balcal::equiangular_design(ic, 12, S(0.5), 3);
    CHECK(std::string(e.name) == "equiangular");
    check_same_design(e, balcal::eabc_mean_design(ic));
    check_same_design(balcal::equiangular_design(ic, 12, S(0.5), 3, CombineRule::sector),
                      balcal::eabc_design(ic));
    check_same_design(balcal::equiangular_design(ic, 12, S(0.5), 12, CombineRule::least_squares),
                      balcal::ls_design(ic));

    // N = 4 at phase ½: the ABC positions (ABC's cyclic triplets are its own; equiangular
    // groups must be disjoint, so 4 positions only make a least-squares design).
    const Design<S> four = balcal::equiangular_design(ic, 4, S(0.5), 4, CombineRule::least_squares);
    const Design<S> abc = balcal::abc_design(ic);
    REQUIRE(four.position_count == 4);
    for (int i = 0; i < 4; ++i) {
      CHECK(four.positions[i].inclination_deg == abc.positions[i].inclination_deg);
      CHECK(four.positions[i].toolface_deg == abc.positions[i].toolface_deg);
    }
    CHECK(four.group_count == 0);
    check_positions(balcal::equiangular_design(ic, 4, S(0.5), 1, CombineRule::least_squares), ic,
                    {45, 135, 225, 315});
  }
  // Phase 0: positions at 0°, 30°, ...; the sectors start half an interval earlier, at −15°.
  const Design<S> p0 = balcal::equiangular_design(S(2), 12, S(0), 3, CombineRule::sector);
  check_positions(p0, S(2), {0, 30, 60, 90, 120, 150, 180, 210, 240, 270, 300, 330});
  CHECK(p0.sector_origin_deg == S(-15));
  // The largest design: 72 positions, 24 triplets.
  const Design<S> big = balcal::equiangular_design(S(2), 72, S(0.5), 3);
  CHECK(big.position_count == 72);
  CHECK(big.group_count == 24);
  CHECK(big.positions[71].toolface_deg == S(357.5));
}

TEMPLATE_TEST_CASE("invalid equiangular parameters give an empty design that calibrate rejects",
                   "[design]", float, double) {
  using S = TestType;
  struct Case {
    const char* what;
    int n;
    int group_size;
    CombineRule rule;
  };
  const Case cases[] = {
      {"N not a multiple of the group size", 10, 3, CombineRule::mean},
      {"N not a multiple (LS)", 10, 4, CombineRule::least_squares},
      {"N too big", 75, 3, CombineRule::mean},
      {"N too big (LS)", 73, 1, CombineRule::least_squares},
      {"N < 3", 2, 1, CombineRule::least_squares},
      {"N < 3 (triplets)", 0, 3, CombineRule::mean},
      {"negative N", -3, 3, CombineRule::mean},
      {"group size 0", 12, 0, CombineRule::least_squares},
      {"mean rule needs triplets", 12, 4, CombineRule::mean},
      {"sector rule needs triplets", 12, 6, CombineRule::sector},
  };
  const std::vector<Vector3<S>> twelve(12, Vector3<S>(S(0), S(0), S(1)));
  for (const Case& c : cases) {
    INFO(c.what);
    const Design<S> d = balcal::equiangular_design(S(1.206), c.n, S(0.5), c.group_size, c.rule);
    CHECK(d.position_count == 0);
    CHECK(d.group_count == 0);
    const auto none = balcal::calibrate<S>(d, std::span<const Vector3<S>>());
    CHECK(none.status == CalibrationStatus::invalid_design);
    CHECK_FALSE(none.correction.has_value());
    const auto some = balcal::calibrate<S>(d, std::span<const Vector3<S>>(twelve));
    CHECK(some.status == CalibrationStatus::invalid_design);
    CHECK_FALSE(some.ok());
    CHECK_FALSE(some.correction.has_value());
  }
}

TEMPLATE_TEST_CASE("EABC geometry: the 15/45/75 triangle and the 14.93 determinant ratio",
                   "[design][eabc]", float, double) {
  using S = TestType;
  const double k5 = 1.0 - std::cos(30.0 * std::numbers::pi / 180.0);
  const Design<S> eabc = balcal::eabc_mean_design(S(1.206));
  // Twice the area of each quadrant's triangle on the unit circle, from the design's positions.
  for (int q = 0; q < 4; ++q) {
    const auto& t = eabc.groups[q];
    const double area2 =
        twice_triangle_area(eabc.positions[t[0]].toolface_deg, eabc.positions[t[1]].toolface_deg,
                            eabc.positions[t[2]].toolface_deg);
    INFO("quadrant " << q);
    CHECK(area2 == Approx(k5).epsilon(double(Tol<S>::relative)));
    CHECK(std::abs(area2 - 0.13397) <= 0.5e-5);  // the paper's printed value
  }
  // ABC triplets: a right triangle on the unit circle, twice its area is 2.
  const Design<S> abc_at = balcal::abc_design(S(1.206));
  for (int g = 0; g < 4; ++g) {
    const auto& t = abc_at.groups[g];
    const double area2 = twice_triangle_area(abc_at.positions[t[0]].toolface_deg,
                                             abc_at.positions[t[1]].toolface_deg,
                                             abc_at.positions[t[2]].toolface_deg);
    CHECK(area2 == Approx(2.0).epsilon(double(Tol<S>::relative)));
  }

  // |det S| of an ideal triplet at Ic is sin²Ic·cosIc·(twice the area), so the ABC/EABC ratio is
  // 2/(1 − cos 30°) = 14.93 at any Ic.
  const double ratio = 2.0 / k5;
  CHECK(ratio == Approx(14.928203230275509).epsilon(1e-15));
  CHECK(std::abs(ratio - 14.93) < 0.005);
  for (const S ic : {S(0.612), S(1.206), S(3.006), S(5.004), S(30)}) {
    const Design<S> abc = balcal::abc_design(ic);
    const Design<S> e = balcal::eabc_mean_design(ic);
    const double si = std::sin(double(balcal::deg_to_rad(ic)));
    const double ci = std::cos(double(balcal::deg_to_rad(ic)));
    for (int g = 0; g < 4; ++g) {
      const double det_abc = std::abs(double(ideal_group_matrix(abc, g).determinant()));
      CHECK(det_abc == Approx(2.0 * si * si * ci).epsilon(double(Tol<S>::det_relative)));
      for (int q = 0; q < 4; ++q) {
        const double det_e = std::abs(double(ideal_group_matrix(e, q).determinant()));
        INFO("Ic = " << ic << ", ABC group " << g << ", EABC-mean quadrant " << q);
        CHECK(det_e == Approx(k5 * si * si * ci).epsilon(double(Tol<S>::det_relative)));
        CHECK(det_abc / det_e == Approx(ratio).epsilon(2 * double(Tol<S>::det_relative)));
      }
    }
  }
}

TEMPLATE_TEST_CASE("the paper's constants k1..k7 from the EABC design's positions",
                   "[design][eabc]", float, double) {
  using S = TestType;
  const Design<S> d = balcal::eabc_mean_design(S(0.612));
  // Quadrant A (group 0): T1 = 0.5·a0, T2 = 1.5·a0, T3 = 2.5·a0 with the interval a0 = 30°.
  const auto& t = d.groups[0];
  const S t1 = d.positions[t[0]].toolface_deg;
  const S t2 = d.positions[t[1]].toolface_deg;
  const S t3 = d.positions[t[2]].toolface_deg;
  const S a0 = t2 - t1;
  REQUIRE(a0 == S(30));
  REQUIRE(t3 - t2 == a0);
  CHECK(t1 == S(0.5) * a0);
  CHECK(t2 == S(1.5) * a0);
  CHECK(t3 == S(2.5) * a0);

  const auto cosd = [](S deg) { return double(balcal::sincos_deg(deg).cos); };
  const double k1 = cosd(t3);             // cos(2.5 a0) = cos 75°
  const double k2 = cosd(t2) - cosd(t3);  // cos(1.5 a0) − cos(2.5 a0)
  const double k3 = cosd(t2);             // cos(1.5 a0) = cos 45°
  const double k4 = cosd(t1);             // cos(0.5 a0) = cos 15°
  const double k5 = 1.0 - cosd(a0);       // 1 − cos a0
  const double k6 = cosd(t3 - t1);        // cos(2 a0) = cos 60°
  const double k7 = cosd(a0);             // cos a0 = cos 30°

  // The paper's printed values, 5 decimals (half a unit of the last digit).
  const double half_unit = 0.5e-5;
  CHECK(std::abs(k1 - 0.25882) <= half_unit);
  CHECK(std::abs(k2 - 0.44829) <= half_unit);
  CHECK(std::abs(k4 - 0.96593) <= half_unit);
  CHECK(std::abs(k5 - 0.13397) <= half_unit);
  CHECK(std::abs(k6 - 0.50000) <= half_unit);
  CHECK(std::abs(k7 - 0.86603) <= half_unit);
  // k3 = cos 45° = 0.707107 is printed as 0.70710: truncated, not rounded (rounded: 0.70711).
  CHECK(std::abs(k3 - 0.70710) <= 1e-5);
  CHECK(std::floor(k3 * 1e5) / 1e5 == Approx(0.70710).margin(1e-12));
  CHECK(std::round(k3 * 1e5) / 1e5 == Approx(0.70711).margin(1e-12));

  // Against the closed forms, to the scalar's precision.
  const double tol = 4.0 * double(std::numeric_limits<S>::epsilon());
  const double deg = std::numbers::pi / 180.0;
  CHECK(std::abs(k1 - std::cos(75 * deg)) <= tol);
  CHECK(std::abs(k2 - (std::cos(45 * deg) - std::cos(75 * deg))) <= tol);
  CHECK(std::abs(k3 - std::sqrt(0.5)) <= tol);
  CHECK(std::abs(k4 - std::cos(15 * deg)) <= tol);
  CHECK(std::abs(k6 - 0.5) <= tol);
  CHECK(std::abs(k7 - std::sqrt(3.0) / 2.0) <= tol);
  // k5 is twice the quadrant triangle's area, and 2/k5 is the paper's "14.9 times".
  CHECK(std::abs(k5 - twice_triangle_area(t1, t2, t3)) <= tol);
  CHECK(std::abs(2.0 / k5 - 14.9) < 0.05);
}
