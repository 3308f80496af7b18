// Error statistics of an inclination set (paper Tables 1–3): aver, p-p, σ (N − 1), RMS, max |·|,
// the dT wrap, the exclusion of undefined toolfaces and the empty and single-point cases.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "balcal/balcal.hpp"
#include "core_test_support.hpp"

using balcal::AttitudeDeg;
using balcal::AttitudeStatus;
using balcal::ErrorAccumulator;
using balcal::SeriesAccumulator;
using balcal::SeriesStats;
using balcal_test::Tol;

namespace {

// The series {1, 2, 4, −3, 6}, by hand:
//   mean = 10/5 = 2,  p-p = 6 − (−3) = 9,  Σ(x − 2)² = 1 + 0 + 4 + 25 + 16 = 46,
//   σ = √(46/4) = 3.391164991562634,  RMS = √(66/5) = 3.633180424916989,  max |x| = 6.
constexpr double series[] = {1, 2, 4, -3, 6};
constexpr double series_mean = 2;
constexpr double series_pp = 9;
constexpr double series_std = 3.391164991562634;
constexpr double series_rms = 3.633180424916989;
constexpr double series_max_abs = 6;

template <class S>
void check_series(const SeriesStats<S>& s, double offset_scale) {
  const double tol = double(Tol<S>::stats);
  CHECK(s.count == 5);
  CHECK(double(s.mean) == Approx(series_mean * offset_scale).epsilon(tol));
  CHECK(double(s.peak_to_peak) == Approx(series_pp * offset_scale).epsilon(tol));
  CHECK(double(s.std_dev) == Approx(series_std * offset_scale).epsilon(tol));
  CHECK(double(s.rms) == Approx(series_rms * offset_scale).epsilon(tol));
  CHECK(double(s.max_abs) == Approx(series_max_abs * offset_scale).epsilon(tol));
  CHECK(double(s.min) == Approx(-3 * offset_scale).epsilon(tol));
  CHECK(double(s.max) == Approx(6 * offset_scale).epsilon(tol));
}

template <class S>
AttitudeDeg<S> solved(S inc, S tf, AttitudeStatus status = AttitudeStatus::ok) {
  return {inc, tf, status};
}

}  // namespace

TEMPLATE_TEST_CASE("SeriesAccumulator against hand-computed figures", "[stats]", float, double) {
  using S = TestType;
  SeriesAccumulator<S> acc;
  for (const double x : series) acc.add(static_cast<S>(x));
  CHECK(acc.count() == 5);
  check_series(acc.result(), 1.0);

  // The same series in hundredths of a degree, typical of toolface errors.
  SeriesAccumulator<S> small;
  for (const double x : series) small.add(static_cast<S>(x * 0.01));
  check_series(small.result(), 0.01);

  // A constant series: p-p and σ are exactly 0.
  SeriesAccumulator<S> constant;
  for (int i = 0; i < 73; ++i) constant.add(S(0.25));
  const auto c = constant.result();
  CHECK(c.count == 73);
  CHECK(c.mean == S(0.25));
  CHECK(c.peak_to_peak == S(0));
  CHECK(c.std_dev == S(0));
  CHECK(c.rms == Approx(0.25).epsilon(double(Tol<S>::stats)));
}

TEMPLATE_TEST_CASE("count 0 gives NaN figures, count 1 a NaN sigma", "[stats]", float, double) {
  using S = TestType;
  const auto empty = SeriesAccumulator<S>().result();
  CHECK(empty.count == 0);
  CHECK(std::isnan(empty.mean));
  CHECK(std::isnan(empty.peak_to_peak));
  CHECK(std::isnan(empty.std_dev));
  CHECK(std::isnan(empty.rms));
  CHECK(std::isnan(empty.max_abs));
  CHECK(std::isnan(empty.min));
  CHECK(std::isnan(empty.max));

  SeriesAccumulator<S> one;
  one.add(S(-0.5));
  const auto s = one.result();
  CHECK(s.count == 1);
  CHECK(s.mean == S(-0.5));
  CHECK(s.peak_to_peak == S(0));
  CHECK(std::isnan(s.std_dev));
  CHECK(s.rms == S(0.5));
  CHECK(s.max_abs == S(0.5));

  const auto none = ErrorAccumulator<S>().result();
  CHECK(none.point_count == 0);
  CHECK(none.inclination_error_deg.count == 0);
  CHECK(std::isnan(none.inclination_error_deg.mean));
  CHECK(none.toolface_error_deg.count == 0);
  CHECK(std::isnan(none.toolface_error_deg.std_dev));
}

TEMPLATE_TEST_CASE("dT is wrapped across 0/360 into (-180, 180]", "[stats]", float, double) {
  using S = TestType;
  CHECK(balcal::toolface_error_deg(S(1), S(359)) == S(2));
  CHECK(balcal::toolface_error_deg(S(359), S(1)) == S(-2));
  CHECK(balcal::toolface_error_deg(S(180), S(0)) == S(180));
  CHECK(balcal::toolface_error_deg(S(0), S(180)) == S(180));
  CHECK(balcal::toolface_error_deg(S(0.25), S(0)) == S(0.25));
  CHECK(balcal::toolface_error_deg(S(359.75), S(0)) == S(-0.25));

  ErrorAccumulator<S> acc;
  acc.add(S(1.206), S(359), solved(S(1.206), S(1)));      // +2
  acc.add(S(1.206), S(1), solved(S(1.206), S(359)));      // −2
  acc.add(S(1.206), S(0), solved(S(1.206), S(359.5)));    // −0.5
  acc.add(S(1.206), S(355), solved(S(1.206), S(355.5)));  // +0.5
  const auto r = acc.result();
  REQUIRE(r.toolface_error_deg.count == 4);
  CHECK(r.toolface_error_deg.mean == Approx(0.0).margin(double(Tol<S>::stats)));
  CHECK(double(r.toolface_error_deg.max) == Approx(2.0).epsilon(double(Tol<S>::stats)));
  CHECK(double(r.toolface_error_deg.min) == Approx(-2.0).epsilon(double(Tol<S>::stats)));
  CHECK(double(r.toolface_error_deg.peak_to_peak) == Approx(4.0).epsilon(double(Tol<S>::stats)));
  CHECK(double(r.toolface_error_deg.max_abs) == Approx(2.0).epsilon(double(Tol<S>::stats)));
  // Σ dT² = 4 + 4 + 0.25 + 0.25 = 8.5: σ = √(8.5/3), RMS = √(8.5/4).
  CHECK(double(r.toolface_error_deg.std_dev) ==
        Approx(std::sqrt(8.5 / 3)).epsilon(double(Tol<S>::stats)));
  CHECK(double(r.toolface_error_deg.rms) ==
        Approx(std::sqrt(8.5 / 4)).epsilon(double(Tol<S>::stats)));
  CHECK(r.inclination_error_deg.count == 4);
  CHECK(r.inclination_error_deg.max_abs == S(0));
}

TEMPLATE_TEST_CASE("ErrorAccumulator: dI and dT series, exclusions counted", "[stats]", float,
                   double) {
  using S = TestType;
  ErrorAccumulator<S> acc;
  // Five good points carrying the hand series as dI (degrees) and as dT (in 1/64 degree, so that
  // T_ref + dT is exact in float too: a float toolface near 300° resolves only 3e-5°).
  constexpr double dt_unit = 1.0 / 64.0;
  for (int i = 0; i < 5; ++i) {
    const S t_ref = S(72) * static_cast<S>(i) + S(1);
    acc.add(S(2), t_ref,
            solved(S(2) + static_cast<S>(series[i]), t_ref + static_cast<S>(series[i] * dt_unit)));
  }
  // Excluded from dT, kept in dI (error 2, which changes the dI series, checked below):
  acc.add(S(2), S(10), solved(S(4), S(0), AttitudeStatus::toolface_undefined));  // vertical tool
  acc.add(S(0), S(10), solved(S(2), S(33)));  // reference I = 0: toolface meaningless
  acc.add(S(2), std::numeric_limits<S>::quiet_NaN(), solved(S(4), S(12)));  // no reference toolface
  // Excluded from both:
  acc.add(S(2), S(10),
          solved(std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::quiet_NaN(),
                 AttitudeStatus::non_finite_input));
  acc.add(S(2), S(10), solved(S(0), S(0), AttitudeStatus::zero_vector));
  acc.add(std::numeric_limits<S>::quiet_NaN(), S(10),
          solved(S(2), S(10)));  // no reference inclination

  const auto r = acc.result();
  CHECK(r.point_count == 11);
  CHECK(r.rejected_count == 3);
  CHECK(r.toolface_undefined_count == 3);
  check_series(r.toolface_error_deg, dt_unit);

  // dI: the series {1, 2, 4, −3, 6} plus three points of error 2 (the solved I 4 or 2 vs 2 or 0).
  const auto& di = r.inclination_error_deg;
  REQUIRE(di.count == 8);
  // Σ = 10 + 6 = 16, mean 2; Σ(x − 2)² = 46 + 0; σ = √(46/7); Σx² = 66 + 12 = 78, RMS = √(78/8).
  const double tol = double(Tol<S>::stats);
  CHECK(double(di.mean) == Approx(2.0).epsilon(tol));
  CHECK(double(di.std_dev) == Approx(std::sqrt(46.0 / 7.0)).epsilon(tol));
  CHECK(double(di.rms) == Approx(std::sqrt(78.0 / 8.0)).epsilon(tol));
  CHECK(double(di.peak_to_peak) == Approx(9.0).epsilon(tol));
  CHECK(double(di.max_abs) == Approx(6.0).epsilon(tol));
}

TEMPLATE_TEST_CASE("ErrorAccumulator over a corrected toolface sweep", "[stats]", float, double) {
  using S = TestType;
  // A TC correction of an affine sensor near vertical: the statistics of its 73-point set agree
  // with a direct computation of the same errors.
  const balcal_test::AffineSensor sensor = balcal_test::random_affine_sensor(4, 5.0);
  const auto d = balcal::tc_design<S>();
  const auto r = balcal::calibrate(d, balcal_test::readings_of(d, sensor).span());
  REQUIRE(r.ok());
  const S inc = S(1.206);
  ErrorAccumulator<S> acc;
  double sum = 0, sum2 = 0, lo = 1e9, hi = -1e9;
  for (int k = 0; k <= 72; ++k) {
    const S t = S(5) * static_cast<S>(k);
    const auto a = balcal::solve_attitude_deg<S>(r.correction->apply(sensor.reading_deg(inc, t)));
    acc.add(inc, t, a);
    const double e = double(balcal::toolface_error_deg(a.toolface_deg, t));
    sum += e;
    sum2 += e * e;
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  }
  const auto s = acc.result();
  CHECK(s.point_count == 73);
  CHECK(s.rejected_count == 0);
  CHECK(s.toolface_undefined_count == 0);
  REQUIRE(s.toolface_error_deg.count == 73);
  const double mean = sum / 73;
  const double var = (sum2 - 73 * mean * mean) / 72;
  CHECK(double(s.toolface_error_deg.mean) == Approx(mean).margin(1e-4 * (hi - lo)));
  CHECK(double(s.toolface_error_deg.std_dev) == Approx(std::sqrt(var)).epsilon(1e-4));
  CHECK(double(s.toolface_error_deg.peak_to_peak) == Approx(hi - lo).epsilon(1e-6));
  CHECK(s.toolface_error_deg.peak_to_peak > S(0.01));  // TC: of order b/k, not zero
}
