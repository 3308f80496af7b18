// Attitude, angles and their edge cases: paper eq. (1) and its inverse, the toolface threshold,
// wrapping conventions and the exact sine/cosine in degrees.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>

#include "balcal/balcal.hpp"
#include "core_test_support.hpp"

using balcal::AttitudeStatus;
using balcal::Vector3;
using balcal_test::Tol;

TEMPLATE_TEST_CASE(
    "g(I,T) -> solve round trip over a grid incl. vertical, horizontal, inverted and 0/360",
    "[attitude]", float, double) {
  using S = TestType;
  const S tol = Tol<S>::round_trip_deg;
  const S inclinations[] = {S(0),     S(1e-6), S(0.001), S(0.612), S(1),
                            S(5.004), S(45),   S(90),    S(135),   S(179.99)};
  const S toolfaces[] = {S(359.999), S(0), S(0.001), S(5), S(45), S(90), S(123.4), S(180), S(270)};
  const bool tiny_is_defined = std::is_same_v<S, double>;  // I = 1e-6°: see the threshold test
  for (const S inc : inclinations) {
    for (const S tf : toolfaces) {
      INFO("I = " << inc << "°, T = " << tf << "°");
      const Vector3<S> g = balcal::gravity_vector_deg(inc, tf);
      CHECK(std::abs(g.norm() - S(1)) <= S(4) * std::numeric_limits<S>::epsilon());
      const balcal::AttitudeDeg<S> a = balcal::solve_attitude_deg<S>(g);
      CHECK(a.inclination_valid());
      CHECK(std::abs(a.inclination_deg - inc) <= tol);
      CHECK(a.toolface_deg >= S(0));
      CHECK(a.toolface_deg < S(360));
      const bool defined = inc > S(1e-5) || (inc > S(0) && tiny_is_defined);
      if (defined) {
        REQUIRE(a.status == AttitudeStatus::ok);
        CHECK(a.toolface_valid());
        CHECK(std::abs(balcal::toolface_error_deg(a.toolface_deg, tf)) <= tol);
      } else {
        CHECK(a.status == AttitudeStatus::toolface_undefined);
        CHECK_FALSE(a.toolface_valid());
        CHECK(a.toolface_deg == S(0));
      }
    }
  }
}

TEMPLATE_TEST_CASE("toolface across 0/360 is continuous and stays in [0, 360)", "[attitude]", float,
                   double) {
  using S = TestType;
  const S tol = Tol<S>::round_trip_deg;
  for (const S inc : {S(0.612), S(5.004), S(90)}) {
    const auto below = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(inc, S(359.999)));
    const auto at = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(inc, S(0)));
    const auto above = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(inc, S(0.001)));
    const auto negative = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(inc, S(-0.001)));
    const auto full_turn = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(inc, S(360)));
    INFO("I = " << inc);
    CHECK(std::abs(below.toolface_deg - S(359.999)) <= tol);
    CHECK(at.toolface_deg == S(0));  // gy is exactly 0: atan2(+0, +x) = +0
    CHECK(std::abs(above.toolface_deg - S(0.001)) <= tol);
    CHECK(std::abs(negative.toolface_deg - S(359.999)) <= tol);
    CHECK(full_turn.toolface_deg == S(0));
    CHECK(std::abs(balcal::toolface_error_deg(above.toolface_deg, below.toolface_deg) - S(0.002)) <=
          S(2) * tol);
  }
}

TEMPLATE_TEST_CASE("vertical tool: toolface undefined, inclination valid", "[attitude]", float,
                   double) {
  using S = TestType;
  // Straight up, straight up at any scale or unit, and straight down.
  for (const S scale : {S(1), S(5), S(1e-30), S(1e30)}) {
    const auto a = balcal::solve_attitude_deg<S>(Vector3<S>(S(0), S(0), scale));
    INFO("scale " << scale);
    CHECK(a.status == AttitudeStatus::toolface_undefined);
    CHECK(a.inclination_valid());
    CHECK_FALSE(a.toolface_valid());
    CHECK(a.inclination_deg == S(0));
    CHECK(a.toolface_deg == S(0));
  }
  const auto down = balcal::solve_attitude_deg<S>(Vector3<S>(S(0), S(0), S(-1)));
  CHECK(down.status == AttitudeStatus::toolface_undefined);
  CHECK(down.inclination_deg == S(180));
  // The I = 0 position of a design, whatever its toolface.
  for (const S tf : {S(0), S(45), S(359.999)}) {
    const auto a = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(S(0), tf));
    CHECK(a.status == AttitudeStatus::toolface_undefined);
    CHECK(a.inclination_deg == S(0));
  }
  // Any scale of a tilted vector solves to the same attitude.
  const Vector3<S> g = balcal::gravity_vector_deg(S(1.206), S(200));
  const auto ref = balcal::solve_attitude_deg<S>(g);
  for (const S scale : {S(5), S(1e-30), S(1e30)}) {
    const auto a = balcal::solve_attitude_deg<S>(Vector3<S>(scale * g));
    CHECK(a.status == AttitudeStatus::ok);
    CHECK(std::abs(a.inclination_deg - ref.inclination_deg) <= Tol<S>::round_trip_deg);
    CHECK(std::abs(a.toolface_deg - ref.toolface_deg) <= Tol<S>::round_trip_deg);
  }
}

TEMPLATE_TEST_CASE("toolface threshold 64 eps: I = 1e-6 deg is ok in double, undefined in float",
                   "[attitude]", float, double) {
  using S = TestType;
  CHECK(balcal::toolface_threshold<S>() == S(64) * std::numeric_limits<S>::epsilon());
  const auto tiny = balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(S(1e-6), S(30)));
  if constexpr (std::is_same_v<S, double>) {
    // sin(1e-6°) = 1.75e-8 ≫ 64·2.2e-16 = 1.4e-14.
    REQUIRE(tiny.status == AttitudeStatus::ok);
    CHECK(std::abs(tiny.toolface_deg - S(30)) <= S(1e-9));
  } else {
    // sin(1e-6°) = 1.75e-8 < 64·1.19e-7 = 7.6e-6.
    CHECK(tiny.status == AttitudeStatus::toolface_undefined);
    CHECK(tiny.toolface_deg == S(0));
  }
  CHECK(std::abs(tiny.inclination_deg - S(1e-6)) <=
        S(1e-6) * S(8) * std::numeric_limits<S>::epsilon());

  // Either side of the threshold angle asin(64 ε), in each scalar.
  const S threshold_deg = balcal::rad_to_deg(std::asin(balcal::toolface_threshold<S>()));
  const auto above =
      balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(S(2) * threshold_deg, S(10)));
  const auto below =
      balcal::solve_attitude_deg<S>(balcal::gravity_vector_deg(S(0.5) * threshold_deg, S(10)));
  INFO("threshold " << threshold_deg << "°");
  CHECK(above.status == AttitudeStatus::ok);
  CHECK(below.status == AttitudeStatus::toolface_undefined);
  CHECK(below.inclination_valid());
  if constexpr (std::is_same_v<S, double>) {
    CHECK(threshold_deg == Approx(8.15e-13).epsilon(0.01));
  } else {
    CHECK(threshold_deg == Approx(4.37e-4).epsilon(0.01));
  }
}

TEMPLATE_TEST_CASE("non-finite input and zero vector", "[attitude]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  for (const Vector3<S>& v : {Vector3<S>(nan, S(0), S(1)), Vector3<S>(S(0), inf, S(1)),
                              Vector3<S>(S(0), S(0), -inf), Vector3<S>(nan, nan, nan)}) {
    const auto d = balcal::solve_attitude_deg<S>(v);
    CHECK(d.status == AttitudeStatus::non_finite_input);
    CHECK(std::isnan(d.inclination_deg));
    CHECK(std::isnan(d.toolface_deg));
    CHECK_FALSE(d.inclination_valid());
    CHECK_FALSE(d.toolface_valid());
    const auto r = balcal::solve_attitude_rad<S>(v);
    CHECK(r.status == AttitudeStatus::non_finite_input);
    CHECK(std::isnan(r.inclination_rad));
    CHECK(std::isnan(r.toolface_rad));
  }
  const auto z = balcal::solve_attitude_deg<S>(Vector3<S>::Zero());
  CHECK(z.status == AttitudeStatus::zero_vector);
  CHECK(z.inclination_deg == S(0));
  CHECK(z.toolface_deg == S(0));
  CHECK_FALSE(z.inclination_valid());
  CHECK_FALSE(z.toolface_valid());
  CHECK(balcal::solve_attitude_rad<S>(Vector3<S>::Zero()).status == AttitudeStatus::zero_vector);
  CHECK(std::string(balcal::to_string(AttitudeStatus::ok)) == "ok");
  CHECK(std::string(balcal::to_string(AttitudeStatus::toolface_undefined)) == "toolface undefined");
  CHECK(std::string(balcal::to_string(AttitudeStatus::zero_vector)) == "zero vector");
  CHECK(std::string(balcal::to_string(AttitudeStatus::non_finite_input)) == "non-finite input");
}

TEMPLATE_TEST_CASE("wrap_deg_360 into [0, 360)", "[angles]", float, double) {
  using S = TestType;
  struct Case {
    S in, out;
  };
  const Case cases[] = {{S(0), S(0)},      {S(360), S(0)},       {S(720), S(0)},
                        {S(-360), S(0)},   {S(-90), S(270)},     {S(450), S(90)},
                        {S(-450), S(270)}, {S(359.5), S(359.5)}, {S(-0.5), S(359.5)},
                        {S(180), S(180)},  {S(-180), S(180)},    {S(36000.25), S(0.25)},
                        {S(1e-3), S(1e-3)}};
  for (const Case& c : cases) {
    INFO(c.in);
    CHECK(balcal::wrap_deg_360(c.in) == c.out);
  }
  // A tiny negative angle rounds up to 360: must come back as 0, never 360.
  for (const S tiny : {S(-1e-20), -std::numeric_limits<S>::denorm_min(), S(-1e-9)}) {
    const S r = balcal::wrap_deg_360(tiny);
    INFO(tiny << " -> " << r);
    CHECK(r >= S(0));
    CHECK(r < S(360));
  }
  CHECK(std::isnan(balcal::wrap_deg_360(std::numeric_limits<S>::quiet_NaN())));
  CHECK(balcal::wrap_deg_360(std::numeric_limits<S>::infinity()) ==
        std::numeric_limits<S>::infinity());
  // Inside (−360, 360) fmod is skipped: the same bits as through fmod, −0 included.
  const auto through_fmod = [](S deg) {
    S r = std::fmod(deg, S(360));
    if (r < S(0)) r += S(360);
    if (r >= S(360)) r = S(0);
    return r;
  };
  for (const S v : {S(0), -S(0), S(359.99997), S(-359.99997), S(-1e-30), S(1e-30), S(123.456),
                    S(-123.456), std::nextafter(S(360), S(0)), std::nextafter(S(-360), S(0))}) {
    INFO(v);
    const S a = balcal::wrap_deg_360(v);
    const S b = through_fmod(v);
    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
  }
}

TEMPLATE_TEST_CASE("wrap_deg_180 into (-180, 180], exact", "[angles]", float, double) {
  using S = TestType;
  struct Case {
    S in, out;
  };
  const Case cases[] = {{S(0), S(0)},         {S(180), S(180)},       {S(-180), S(180)},
                        {S(540), S(180)},     {S(-540), S(180)},      {S(190), S(-170)},
                        {S(-190), S(170)},    {S(359), S(-1)},        {S(-359), S(1)},
                        {S(181), S(-179)},    {S(-179.5), S(-179.5)}, {S(179.5), S(179.5)},
                        {S(720.25), S(0.25)}, {S(-720.25), S(-0.25)}};
  for (const Case& c : cases) {
    INFO(c.in);
    CHECK(balcal::wrap_deg_180(c.in) == c.out);
  }
  // Small errors of either sign are returned exactly (the reduction is exact): a toolface error
  // of −1e-5° must not be rounded to a multiple of ulp(360).
  for (const S e : {S(1e-5), S(-1e-5), S(-1e-20), S(-0.001), S(-3.25e-3)}) {
    INFO(e);
    CHECK(balcal::wrap_deg_180(e) == e);
    CHECK(balcal::wrap_deg_180(e + S(360)) ==
          Approx(double(e)).margin(double(balcal_test::ulp_of_360<S>())));
  }
  CHECK(std::isnan(balcal::wrap_deg_180(std::numeric_limits<S>::quiet_NaN())));
}

TEMPLATE_TEST_CASE("sincos_deg exact at multiples of 90 deg, accurate elsewhere", "[angles]", float,
                   double) {
  using S = TestType;
  for (int k = -12; k <= 12; ++k) {
    const S deg = S(90) * static_cast<S>(k);
    const balcal::SinCos<S> sc = balcal::sincos_deg(deg);
    const int q = ((k % 4) + 4) % 4;
    const S s_expected[] = {S(0), S(1), S(0), S(-1)};
    const S c_expected[] = {S(1), S(0), S(-1), S(0)};
    INFO(deg << "°");
    CHECK(sc.sin == s_expected[q]);
    CHECK(sc.cos == c_expected[q]);
  }
  CHECK(balcal::sincos_deg(S(720)).sin == S(0));
  CHECK(balcal::sincos_deg(S(720)).cos == S(1));
  CHECK(balcal::sincos_deg(S(-90)).sin == S(-1));
  CHECK(balcal::sincos_deg(S(-90)).cos == S(0));
  CHECK(balcal::sincos_deg(S(-270)).sin == S(1));
  const Vector3<S> x_up = balcal::gravity_vector_deg(S(90), S(0));
  const Vector3<S> y_up = balcal::gravity_vector_deg(S(90), S(90));
  const Vector3<S> z_up = balcal::gravity_vector_deg(S(0), S(0));
  CHECK(x_up == Vector3<S>(S(1), S(0), S(0)));
  CHECK(y_up == Vector3<S>(S(0), S(1), S(0)));
  CHECK(z_up == Vector3<S>(S(0), S(0), S(1)));

  const S eps = std::numeric_limits<S>::epsilon();
  for (const double deg :
       {30.0, -30.0, 1e-6, 0.612, 44.999, 45.0, 135.0, 200.0, 359.999, 1000.5, -1000.5}) {
    const balcal::SinCos<S> sc = balcal::sincos_deg(static_cast<S>(deg));
    const double rad = static_cast<double>(static_cast<S>(deg)) * std::numbers::pi / 180.0;
    INFO(deg << "°");
    CHECK(std::abs(double(sc.sin) - std::sin(rad)) <= 8.0 * double(eps));
    CHECK(std::abs(double(sc.cos) - std::cos(rad)) <= 8.0 * double(eps));
  }
  CHECK(balcal::sincos_deg(S(30)).sin == Approx(0.5).epsilon(double(2 * eps)));
  CHECK(balcal::sincos_deg(S(60)).cos == Approx(0.5).epsilon(double(2 * eps)));
  CHECK(std::isnan(balcal::sincos_deg(std::numeric_limits<S>::infinity()).sin));
  CHECK(std::isnan(balcal::sincos_deg(std::numeric_limits<S>::quiet_NaN()).cos));
}

TEMPLATE_TEST_CASE("degree and radian variants agree", "[attitude][angles]", float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  CHECK(balcal::deg_to_rad(S(180)) == std::numbers::pi_v<S>);
  CHECK(balcal::rad_to_deg(std::numbers::pi_v<S>) == S(180));
  CHECK(balcal::rad_to_deg(balcal::deg_to_rad(S(37.5))) == Approx(37.5).epsilon(double(4 * eps)));
  for (const S inc : {S(0.612), S(1.206), S(5.004), S(60), S(120), S(179.99)}) {
    for (const S tf : {S(0.001), S(15), S(100), S(181), S(270), S(359.999)}) {
      INFO("I = " << inc << ", T = " << tf);
      const Vector3<S> gd = balcal::gravity_vector_deg(inc, tf);
      const Vector3<S> gr =
          balcal::gravity_vector_rad(balcal::deg_to_rad(inc), balcal::deg_to_rad(tf));
      CHECK(balcal_test::max_abs_diff(gd, gr) <= S(8) * eps);
      const auto ad = balcal::solve_attitude_deg<S>(gd);
      const auto ar = balcal::solve_attitude_rad<S>(gd);
      REQUIRE(ad.status == AttitudeStatus::ok);
      REQUIRE(ar.status == AttitudeStatus::ok);
      CHECK(ar.toolface_rad >= S(0));
      CHECK(ar.toolface_rad < S(2) * std::numbers::pi_v<S>);
      CHECK(std::abs(balcal::rad_to_deg(ar.inclination_rad) - ad.inclination_deg) <=
            Tol<S>::round_trip_deg);
      CHECK(std::abs(balcal::toolface_error_deg(balcal::rad_to_deg(ar.toolface_rad),
                                                ad.toolface_deg)) <= Tol<S>::round_trip_deg);
    }
  }
  // Near 360° in radians: −tiny + 2π must not give 2π.
  const auto r =
      balcal::solve_attitude_rad<S>(Vector3<S>(S(1), -std::numeric_limits<S>::denorm_min(), S(0)));
  CHECK(r.toolface_rad >= S(0));
  CHECK(r.toolface_rad < S(2) * std::numbers::pi_v<S>);
}

namespace {

/// Distance in units in the last place: the difference of the doubles' positions on the line of
/// representable numbers (±0 both at 0).
std::int64_t ulp_distance(double a, double b) {
  const auto ordered = [](double x) {
    std::int64_t i = 0;
    std::memcpy(&i, &x, sizeof i);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  };
  const std::int64_t d = ordered(a) - ordered(b);
  return d < 0 ? -d : d;
}

}  // namespace

TEST_CASE("sincos_deg_poly: within 2 ulp of sincos_deg on [-360, 720] deg, exact at 90 deg",
          "[angles]") {
  std::int64_t max_sin = 0;
  std::int64_t max_cos = 0;
  long count = 0;
  const auto check = [&](double deg) {
    const balcal::SinCos<double> p = balcal::sincos_deg_poly(deg);
    const balcal::SinCos<double> l = balcal::sincos_deg(deg);
    const std::int64_t ds = ulp_distance(p.sin, l.sin);
    const std::int64_t dc = ulp_distance(p.cos, l.cos);
    if (ds > 2 || dc > 2) FAIL_CHECK(deg << "°: sin " << ds << " ulp, cos " << dc << " ulp");
    max_sin = std::max(max_sin, ds);
    max_cos = std::max(max_cos, dc);
    ++count;
  };
  // A dense sweep (1.08 million angles, steps of 0.001° shifted off the round numbers) ...
  for (long k = 0; k <= 1'080'000; ++k) check(-360.0 + 0.001 * static_cast<double>(k) + 1.7e-7);
  // ... the quadrant edges (multiples of 45°) and their neighbours within 64 ulp ...
  for (int k = -8; k <= 16; ++k) {
    double deg = 45.0 * k;
    double up = deg;
    double down = deg;
    check(deg);
    for (int u = 0; u < 64; ++u) {
      up = std::nextafter(up, 1e9);
      down = std::nextafter(down, -1e9);
      check(up);
      check(down);
    }
  }
  // ... and small angles, where sin is its argument.
  for (double deg = 1e-300; deg < 1; deg *= 1.37) {
    check(deg);
    check(-deg);
  }
  INFO(count << " angles: max " << max_sin << " ulp (sin), " << max_cos << " ulp (cos)");
  CHECK(max_sin <= 2);
  CHECK(max_cos <= 2);
  WARN("sincos_deg_poly vs sincos_deg over " << count << " angles: max " << max_sin
                                             << " ulp (sin), " << max_cos << " ulp (cos)");

  // The same exact values at multiples of 90°, signs of zero included; NaN for non-finite input.
  for (int k = -12; k <= 12; ++k) {
    const double deg = 90.0 * k;
    const balcal::SinCos<double> p = balcal::sincos_deg_poly(deg);
    const balcal::SinCos<double> l = balcal::sincos_deg(deg);
    INFO(deg << "°");
    CHECK(p.sin == l.sin);
    CHECK(p.cos == l.cos);
    CHECK(std::signbit(p.sin) == std::signbit(l.sin));
    CHECK(std::signbit(p.cos) == std::signbit(l.cos));
  }
  CHECK(balcal::sincos_deg_poly(1e6 + 0.5).sin == balcal::sincos_deg(1e6 + 0.5).sin);
  CHECK(std::isnan(balcal::sincos_deg_poly(std::numeric_limits<double>::infinity()).sin));
  CHECK(std::isnan(balcal::sincos_deg_poly(std::numeric_limits<double>::quiet_NaN()).cos));
}

TEST_CASE("trig_kernel: sin and cos within 1 ulp of long double on [-pi/4, pi/4]", "[angles]") {
  // The kernels against the x87 long double sinl/cosl (64-bit significand: its own error is
  // far below a double's ulp), at the same double argument.
  namespace k = balcal::detail::trig_kernel;
  double max_sin = 0;
  double max_cos = 0;
  const auto ulps = [](double got, long double want) {
    const double w = static_cast<double>(want);
    const double ulp = std::nextafter(std::abs(w), 1e9) - std::abs(w);
    return static_cast<double>(std::abs(static_cast<long double>(got) - want) / ulp);
  };
  const int n = 1'000'000;
  for (int i = -n; i <= n; ++i) {
    const double x = std::numbers::pi / 4 * static_cast<double>(i) / n;
    max_sin = std::max(max_sin, ulps(k::sin_kernel(x), std::sin(static_cast<long double>(x))));
    max_cos = std::max(max_cos, ulps(k::cos_kernel(x), std::cos(static_cast<long double>(x))));
  }
  if constexpr (std::numeric_limits<long double>::digits >= 64) {
    CHECK(max_sin < 1.0);
    CHECK(max_cos < 1.0);
  }
  WARN("trig_kernel vs long double: max " << max_sin << " ulp (sin), " << max_cos << " ulp (cos)");
}
