// The exact first-order error model (include/balcal/error_model.hpp), checked against
//   - central finite differences of the core itself (calibrate → apply → solve_attitude), with a
//     fourth-order stencil, relative 1e-6 in double;
//   - Monte Carlo: 10⁵ trials of noisy readings through calibrate(), σ within 3 standard errors
//     (the standard error of a sample σ from N trials is σ/√(2N));
//   - the float instantiation against the double one (finite differences are meaningless in float).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Geometry>

#include "balcal/balcal.hpp"
#include "balcal/error_model.hpp"
#include "balcal/prediction.hpp"

namespace {

using balcal::AffineSensorModel;
using balcal::Design;
using balcal::Matrix3;
using balcal::Vector3;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// --- A seeded normal generator of our own: splitmix64 and Marsaglia's polar method -------------
class NormalRng {
 public:
  explicit NormalRng(std::uint64_t seed) noexcept : state_(seed) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform_pm1() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-52 - 1.0; }
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0, v = 0, s = 0;
    do {
      u = uniform_pm1();
      v = uniform_pm1();
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }
  Vec3 normal3() noexcept {
    const double a = normal();
    const double b = normal();
    return {a, b, normal()};
  }

 private:
  std::uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

/// A 5 V/g sensor with 2% scale/misalignment errors and a bias of up to 5 mg, from a seed.
AffineSensorModel<double> test_sensor(std::uint64_t seed) {
  NormalRng r(seed);
  AffineSensorModel<double> s;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) s.K(i, j) = 5.0 * ((i == j ? 1.0 : 0.0) + 0.02 * r.uniform_pm1());
  }
  for (int i = 0; i < 3; ++i) s.b(i) = 5.0 * 5e-3 * r.uniform_pm1();
  return s;
}

/// Fourth-order central difference (f(−2h) − 8f(−h) + 8f(h) − f(2h))/(12h) of a vector/matrix
/// valued function of a scalar.
template <class F>
auto derivative(F&& f, double h) {
  using R = decltype(f(0.0));
  const R a = f(-2 * h), b = f(-h), c = f(h), d = f(2 * h);
  return R((a - 8 * b + 8 * c - d) / (12 * h));
}

/// I and T (radians) of G, T unwrapped near `t_ref` so differences never jump by 2π.
Eigen::Vector2d attitude_rad(const Vec3& G, double t_ref) {
  const balcal::AttitudeRad<double> a = balcal::solve_attitude_rad<double>(G);
  double t = a.toolface_rad;
  while (t - t_ref > M_PI) t -= 2 * M_PI;
  while (t - t_ref < -M_PI) t += 2 * M_PI;
  return {a.inclination_rad, t};
}

balcal::PositionVectors<double> readings_of(const Design<double>& d,
                                            const AffineSensorModel<double>& s) {
  return balcal::design_readings(d, s);
}

Mat3 calibrated_matrix(const Design<double>& d, const balcal::PositionVectors<double>& r) {
  const balcal::CalibrationResult<double> c = balcal::calibrate(d, r.span());
  REQUIRE(c.ok());
  return c.correction->matrix();
}

/// Designs covered: every rule, triplets and LS, near-vertical and TC.
std::vector<Design<double>> all_designs() {
  std::vector<Design<double>> v;
  v.push_back(balcal::tc_design<double>());
  v.push_back(balcal::bc_design<double>(1.206));
  v.push_back(balcal::abc_design<double>(0.612));
  v.push_back(balcal::eabc_mean_design<double>(1.206));
  v.push_back(balcal::eabc_design<double>(0.612));
  v.push_back(balcal::ls_design<double>(1.998));
  // LS over mixed inclinations.
  const std::array<balcal::Position<double>, 7> mixed{{{1.0, 10.0},
                                                       {1.5, 70.0},
                                                       {2.0, 130.0},
                                                       {1.0, 200.0},
                                                       {3.0, 250.0},
                                                       {2.5, 320.0},
                                                       {90.0, 45.0}}};
  Design<double> ls_mixed =
      balcal::ls_design<double>(std::span<const balcal::Position<double>>(mixed));
  v.push_back(ls_mixed);
  v.push_back(balcal::equiangular_design<double>(2.0, 18, 0.5, 3, balcal::CombineRule::mean));
  return v;
}

/// Max |a − b| over max |b|: the norm-relative error of a set of derivatives.
struct RelErr {
  double max_err = 0;
  double max_ref = 0;
  template <class A, class B>
  void add(const Eigen::MatrixBase<A>& analytic, const Eigen::MatrixBase<B>& reference) {
    max_err = std::max(max_err, (analytic - reference).cwiseAbs().maxCoeff());
    max_ref = std::max(max_ref, reference.cwiseAbs().maxCoeff());
  }
  [[nodiscard]] double value() const { return max_err / max_ref; }
};

/// Evaluation toolfaces away from the EABC boundaries (0°, 90°, 180°, 270°).
constexpr std::array<double, 5> eval_toolfaces{{37.0, 100.0, 163.0, 200.0, 291.0}};
constexpr std::array<double, 3> eval_inclinations{{0.612, 1.206, 3.006}};

}  // namespace

TEMPLATE_TEST_CASE("the accelerometer model: its formula, its affine part, its axes", "[sensor]",
                   float, double) {
  using S = TestType;
  const S tol = std::is_same_v<S, float> ? S(2e-6) : S(1e-14);  // relative to the 5-unit reading
  Matrix3<S> m;
  m << 0, S(0.35), S(-0.6), S(-0.25), 0, S(0.45), S(0.3), S(-0.4), 0;
  balcal::AccelerometerModel<S> a;
  a.sensitivity = 5;
  a.axes = balcal::misaligned_axes(m);
  a.scale_error_ppm << 420, -310, 150;
  a.bias_mg << S(1.2), S(2.4), S(-1.2);
  // Each axis unit, tilted towards case axis j by m_ij mrad.
  for (int i = 0; i < 3; ++i) {
    CHECK(std::abs(a.axes.row(i).norm() - S(1)) < tol);
    for (int j = 0; j < 3; ++j) {
      if (j != i) CHECK(std::abs(a.axes(i, j) / a.axes(i, i) - S(1e-3) * m(i, j)) < tol);
    }
  }
  // Without the second-order terms the model is its affine part, K·g + b.
  const balcal::AffineSensorModel<S> affine = a.affine();
  for (const Vector3<S>& g : {Vector3<S>(S(0.3), S(-0.2), S(0.93)), Vector3<S>(0, 0, 1),
                              Vector3<S>(S(0.05), S(0.02), S(-0.99))}) {
    CHECK((a.reading(g) - affine.reading(g)).norm() < 5 * tol);
  }
  CHECK((a.reading_deg(S(1.5), S(200)) - affine.reading_deg(S(1.5), S(200))).norm() < 5 * tol);
  // The second-order terms, against the formula in matrix form: 10⁻⁶·sensitivity·(q∘a∘a +
  // (C·a)∘a), a = A·g.
  a.quadratic_ug_per_g2 << 40, -30, 25;
  a.cross_axis_ug_per_g2 << 0, 15, -20, 10, 0, 25, -15, 20, 0;
  const Vector3<S> g(S(0.6), S(-0.48), S(0.64));
  const Vector3<S> ag = a.axes * g;
  const Vector3<S> second = S(1e-6) * a.sensitivity *
                            (a.quadratic_ug_per_g2.cwiseProduct(ag).cwiseProduct(ag) +
                             (a.cross_axis_ug_per_g2 * ag).cwiseProduct(ag));
  CHECK((a.reading(g) - affine.reading(g) - second).norm() < 5 * tol);
  CHECK(second.norm() > S(5e-5));  // the terms are there, above the tolerance
}

TEST_CASE("attitude_gradient matches finite differences at every toolface", "[error_model]") {
  RelErr inc, tf;
  for (const double scale : {1.0, 5.0}) {
    for (const double i : {0.05, 0.612, 1.206, 5.004, 30.0, 90.0, 135.0, 179.0}) {
      for (const double t : {0.0, 15.0, 45.0, 90.0, 180.0, 270.0, 300.0, 359.9}) {
        const Vec3 G = scale * balcal::gravity_vector_deg(i, t);
        const balcal::AttitudeGradient<double> a = balcal::attitude_gradient<double>(G);
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        const double t_ref = balcal::deg_to_rad(t);
        const double h = 1e-4 * scale * std::max(std::sin(balcal::deg_to_rad(i)), 1e-3);
        Eigen::Matrix<double, 2, 3> fd;
        for (int k = 0; k < 3; ++k) {
          fd.col(k) =
              derivative([&](double e) { return attitude_rad(G + e * Vec3::Unit(k), t_ref); }, h);
        }
        inc.add(a.inclination, fd.row(0));
        tf.add(a.toolface, fd.row(1));
        // Only the direction of G matters.
        CHECK(std::abs(a.inclination.dot(G)) <= 1e-12 * a.inclination.norm() * G.norm());
        CHECK(std::abs(a.toolface.dot(G)) <= 1e-12 * a.toolface.norm() * G.norm());
      }
    }
  }
  INFO("dI/dG relative error " << inc.value() << ", dT/dG " << tf.value());
  CHECK(inc.value() < 1e-6);
  CHECK(tf.value() < 1e-6);

  // Where the angles are undefined the rows are NaN and the status says why.
  const auto vertical = balcal::attitude_gradient<double>(Vec3(0, 0, 1));
  CHECK(vertical.status == balcal::AttitudeStatus::toolface_undefined);
  CHECK(std::isnan(vertical.toolface(0)));
  CHECK(std::isnan(vertical.inclination(0)));
  CHECK(balcal::attitude_gradient<double>(Vec3::Zero()).status ==
        balcal::AttitudeStatus::zero_vector);
  CHECK(balcal::attitude_gradient<double>(Vec3(NAN, 0, 1)).status ==
        balcal::AttitudeStatus::non_finite_input);
}

TEST_CASE("group and combined matrix derivatives match finite differences of calibrate()",
          "[error_model]") {
  const AffineSensorModel<double> sensor = test_sensor(11);
  for (const Design<double>& d : all_designs()) {
    INFO("design " << d.name << " rule " << balcal::to_string(d.rule) << " positions "
                   << d.position_count);
    const balcal::PositionVectors<double> r0 = readings_of(d, sensor);
    const balcal::SensitivityResult<double> lin = balcal::linearize_design(d, r0.span());
    REQUIRE(lin.ok());
    const balcal::DesignSensitivity<double>& s = *lin.sensitivity;
    const double h = 1e-5 * 5.0;
    RelErr combined, groups;
    for (int j = 0; j < d.position_count; ++j) {
      for (int axis = 0; axis < 3; ++axis) {
        const auto perturbed = [&](double e) {
          balcal::PositionVectors<double> r = r0;
          r.values[j](axis) += e;
          return r;
        };
        const Mat3 fd = derivative([&](double e) { return calibrated_matrix(d, perturbed(e)); }, h);
        combined.add(s.matrix_derivative(j, axis), fd);
        for (int g = 0; g < s.correction().group_count(); ++g) {
          const Mat3 fdg = derivative(
              [&](double e) {
                const auto c = balcal::calibrate(d, perturbed(e).span());
                return Mat3(c.correction->group_matrix(g));
              },
              h);
          groups.add(s.group_matrix_derivative(g, j, axis), fdg);
        }
      }
    }
    INFO("dC relative error " << combined.value() << ", dC_g " << groups.value());
    CHECK(combined.value() < 1e-6);
    if (s.correction().group_count() > 0) CHECK(groups.value() < 1e-6);  // LS has no groups
  }
}

TEST_CASE("attitude sensitivities match finite differences of calibrate → apply → solve",
          "[error_model]") {
  const AffineSensorModel<double> sensor = test_sensor(12);
  for (const Design<double>& d : all_designs()) {
    const balcal::PositionVectors<double> r0 = readings_of(d, sensor);
    const balcal::SensitivityResult<double> lin = balcal::linearize_design(d, r0.span());
    REQUIRE(lin.ok());
    const balcal::DesignSensitivity<double>& s = *lin.sensitivity;
    const balcal::Correction<double> c0 = s.correction();
    const double h = 1e-5 * 5.0;
    RelErr cal, ev, jac;
    for (const double i : eval_inclinations) {
      for (const double t : eval_toolfaces) {
        const Vec3 M = sensor.reading_deg(i, t);
        const balcal::AttitudeSensitivity<double> a = s.attitude_sensitivity(M);
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        const double t_ref = balcal::deg_to_rad(a.solved.toolface_deg);
        for (int j = 0; j < d.position_count; ++j) {
          Eigen::Matrix<double, 2, 3> fd;
          Mat3 fdg;
          for (int axis = 0; axis < 3; ++axis) {
            const auto corrected = [&](double e) {
              balcal::PositionVectors<double> r = r0;
              r.values[j](axis) += e;
              const auto c = balcal::calibrate(d, r.span());
              return Vec3(c.correction->apply(M));
            };
            fd.col(axis) =
                derivative([&](double e) { return attitude_rad(corrected(e), t_ref); }, h);
            fdg.col(axis) = derivative(corrected, h);
          }
          cal.add(a.calibration[j], fd);
          jac.add(s.corrected_jacobian(M, j), fdg);
        }
        Eigen::Matrix<double, 2, 3> fdm;
        for (int axis = 0; axis < 3; ++axis) {
          fdm.col(axis) = derivative(
              [&](double e) { return attitude_rad(c0.apply(M + e * Vec3::Unit(axis)), t_ref); }, h);
        }
        ev.add(a.evaluation, fdm);
      }
    }
    INFO("design " << d.name << ": d(I,T)/ds relative error " << cal.value() << ", dG/ds "
                   << jac.value() << ", d(I,T)/dM " << ev.value());
    CHECK(cal.value() < 1e-6);
    CHECK(jac.value() < 1e-6);
    CHECK(ev.value() < 1e-6);
  }
}

TEST_CASE("the sector rule uses its own group only; the mean rule all groups", "[error_model]") {
  const AffineSensorModel<double> sensor = test_sensor(13);
  const auto sector = balcal::linearize_design(balcal::eabc_design<double>(1.206), sensor);
  const auto mean = balcal::linearize_design(balcal::eabc_mean_design<double>(1.206), sensor);
  REQUIRE(sector.ok());
  REQUIRE(mean.ok());
  const Vec3 M = sensor.reading_deg(1.206, 100.0);  // quadrant 1: positions 3, 4, 5
  const auto s = sector.sensitivity->attitude_sensitivity(M);
  const auto m = mean.sensitivity->attitude_sensitivity(M);
  CHECK(s.sector == 1);
  CHECK(m.sector == -1);
  for (int j = 0; j < 12; ++j) {
    const bool own = j >= 3 && j < 6;
    CHECK((s.calibration[j].norm() > 0) == own);
    CHECK(m.calibration[j].norm() > 0);
  }
}

TEST_CASE("float instantiation agrees with double within its precision", "[error_model]") {
  // Finite differences cannot reach useful accuracy in float (ε = 1.2e-7 against condition
  // numbers up to 1.5e3), so the float model is checked against the double model, which the
  // finite-difference tests above verify. Measured worst norm-relative differences (GCC 12,
  // -O3): ABC(0.612) 2.2e-7, EABC(0.612) 1.1e-6, LS(0.612) 3.2e-7; the bound 2e-5 is about
  // 0.2·ε_float·cond(S) for the EABC quadrant (cond 1482), a margin of ~20 over the measurement.
  const AffineSensorModel<double> sd = test_sensor(14);
  AffineSensorModel<float> sf;
  sf.K = sd.K.cast<float>();
  sf.b = sd.b.cast<float>();
  struct Case {
    Design<double> d;
    Design<float> f;
  };
  const std::array<Case, 3> cases{
      {{balcal::abc_design<double>(0.612), balcal::abc_design<float>(0.612f)},
       {balcal::eabc_mean_design<double>(0.612), balcal::eabc_mean_design<float>(0.612f)},
       {balcal::ls_design<double>(0.612), balcal::ls_design<float>(0.612f)}}};
  for (const Case& c : cases) {
    const auto ld = balcal::linearize_design(c.d, sd);
    const auto lf = balcal::linearize_design(c.f, sf);
    REQUIRE(ld.ok());
    REQUIRE(lf.ok());
    RelErr err;
    for (const double t : eval_toolfaces) {
      const auto ad = ld.sensitivity->attitude_sensitivity(sd.reading_deg(1.206, t));
      const auto af =
          lf.sensitivity->attitude_sensitivity(sf.reading_deg(1.206f, static_cast<float>(t)));
      for (int j = 0; j < c.d.position_count; ++j)
        err.add(af.calibration[j].cast<double>(), ad.calibration[j]);
      err.add(af.evaluation.cast<double>(), ad.evaluation);
    }
    INFO("design " << c.d.name << " float vs double " << err.value());
    CHECK(err.value() < 2e-5);
  }
}

namespace {

/// Runs `trials` noisy calibrations of `d` with `sensor`, and evaluates at each (I, T) a noisy
/// evaluation reading; compares the sample σ and mean with the prediction.
/// Turntable noise σ, degrees: inclination and toolface positioning, axis play.
struct StandNoise {
  double inclination = 0, toolface = 0, play = 0;
};

Vec3 tilted_gravity(double i_deg, double t_deg, double tx, double ty);

/// A reading at nominal (I, T) with random turntable errors drawn from `rng` (4 deviates, in the
/// simulator's order) and reading noise L·z (3 deviates).
Vec3 noisy_reading(const AffineSensorModel<double>& sensor, double i, double t,
                   const StandNoise& stand, const Mat3& chol, NormalRng& rng) {
  const double di = stand.inclination * rng.normal();
  const double dt = stand.toolface * rng.normal();
  const double px = balcal::deg_to_rad(stand.play) * rng.normal();
  const double py = balcal::deg_to_rad(stand.play) * rng.normal();
  const Vec3 g = stand.inclination == 0 && stand.toolface == 0 && stand.play == 0
                     ? Vec3(balcal::gravity_vector_deg(i, t))
                     : tilted_gravity(i + di, t + dt, px, py);
  return sensor.reading(g) + chol * rng.normal3();
}

void check_monte_carlo(const Design<double>& d, const AffineSensorModel<double>& sensor,
                       const Mat3& cal_chol, const Mat3& eval_chol,
                       std::span<const std::array<double, 2>> points, int trials,
                       std::uint64_t seed, const StandNoise& stand = {}) {
  const bool check_mean = stand.inclination == 0 && stand.toolface == 0 && stand.play == 0;
  INFO("design " << d.name << " at Ic " << d.positions[0].inclination_deg << ", stand noise "
                 << stand.inclination << "/" << stand.toolface << "/" << stand.play << " deg");
  balcal::ReadingNoise<double> noise;
  noise.calibration = cal_chol * cal_chol.transpose();
  noise.evaluation = eval_chol * eval_chol.transpose();
  noise.inclination_positioning_deg = stand.inclination;
  noise.toolface_positioning_deg = stand.toolface;
  noise.axis_play_deg = stand.play;
  const auto lin = balcal::linearize_design(d, sensor);
  REQUIRE(lin.ok());
  const balcal::ErrorPredictor<double> predictor(*lin.sensitivity, sensor, noise);

  const balcal::PositionVectors<double> r0 = readings_of(d, sensor);
  std::vector<balcal::SeriesAccumulator<double>> di(points.size()), dt(points.size());
  NormalRng rng(seed);
  int failed = 0;  // counted, not REQUIREd per trial: Catch assertions are slow in a hot loop
  for (int n = 0; n < trials; ++n) {
    balcal::PositionVectors<double> r = r0;
    for (int j = 0; j < r.count; ++j) {
      r.values[j] = noisy_reading(sensor, d.positions[j].inclination_deg,
                                  d.positions[j].toolface_deg, stand, cal_chol, rng);
    }
    const auto c = balcal::calibrate(d, r.span());
    if (!c.ok()) {
      ++failed;
      continue;
    }
    for (std::size_t p = 0; p < points.size(); ++p) {
      const Vec3 M = noisy_reading(sensor, points[p][0], points[p][1], stand, eval_chol, rng);
      const auto a = balcal::solve_attitude_deg<double>(c.correction->apply(M));
      di[p].add(a.inclination_deg - points[p][0]);
      dt[p].add(balcal::toolface_error_deg(a.toolface_deg, points[p][1]));
    }
  }
  REQUIRE(failed == 0);
  const double se_sigma = 3.0 / std::sqrt(2.0 * trials);  // 3 standard errors, relative
  for (std::size_t p = 0; p < points.size(); ++p) {
    const balcal::PointPrediction<double> pred = predictor.point(points[p][0], points[p][1]);
    const auto si = di[p].result();
    const auto st = dt[p].result();
    INFO("I " << points[p][0] << " T " << points[p][1] << ": sigma_I predicted "
              << pred.sigma.inclination_deg << " MC " << si.std_dev << "; sigma_T predicted "
              << pred.sigma.toolface_deg << " MC " << st.std_dev << "; mean dT predicted "
              << pred.toolface_error_deg << " MC " << st.mean);
    CHECK(std::abs(si.std_dev / pred.sigma.inclination_deg - 1) < se_sigma);
    CHECK(std::abs(st.std_dev / pred.sigma.toolface_deg - 1) < se_sigma);
    // The mean is the exact nominal error (3 standard errors of a mean: 3σ/√N) — to first order.
    // With the stand noise the mean of dI shows the second-order bias a first-order model does not
    // claim: measured 2.2e-4° at I = 3.006° (σ_I 0.011°) for EABC(0.612), 6.4e-5° with half the
    // stand noise (quadratic); so those runs check σ only.
    if (check_mean) {
      CHECK(std::abs(si.mean - pred.inclination_error_deg) <
            3 * pred.sigma.inclination_deg / std::sqrt(trials));
      CHECK(std::abs(st.mean - pred.toolface_error_deg) <
            3 * pred.sigma.toolface_deg / std::sqrt(trials));
    }
  }
}

}  // namespace

TEST_CASE("sigma_I and sigma_T agree with a Monte Carlo of 1e5 calibrations",
          "[error_model][monte_carlo][heavy]") {
  // Noise of a few µg (volts at 5 V/g): small enough against σ_min(S_g) (≈ 3e-3 V for an EABC
  // quadrant at 0.612°) that the second-order term is far below the 0.67% the test resolves.
  // Correlated axes, different for calibration and evaluation readings.
  Mat3 cal_chol;
  cal_chol << 8e-6, 0, 0, 3e-6, 6e-6, 0, -2e-6, 1e-6, 1e-5;
  Mat3 eval_chol;
  eval_chol << 1.2e-5, 0, 0, 0, 1e-5, 0, 4e-6, 0, 9e-6;
  const AffineSensorModel<double> sensor = test_sensor(21);
  const std::array<std::array<double, 2>, 2> near{{{0.612, 100.0}, {3.006, 200.0}}};
  const std::array<std::array<double, 2>, 2> mid{{{1.206, 37.0}, {5.004, 291.0}}};
  constexpr int trials = 100000;
  check_monte_carlo(balcal::eabc_mean_design<double>(0.612), sensor, cal_chol, eval_chol, near,
                    trials, 1);
  check_monte_carlo(balcal::eabc_design<double>(1.206), sensor, cal_chol, eval_chol, mid, trials,
                    2);
  check_monte_carlo(balcal::ls_design<double>(1.998), sensor, cal_chol, eval_chol, near, trials, 4);
  // The blend inside its bands: two quadrant matrices weighted 1 − ν and ν (ν ≈ 0.19 and 0.13).
  const std::array<std::array<double, 2>, 2> band{{{0.612, 95.0}, {1.206, 354.0}}};
  check_monte_carlo(balcal::eabc_blend_design<double>(0.612), sensor, cal_chol, eval_chol, band,
                    trials, 8);
  check_monte_carlo(balcal::tc_design<double>(), sensor, cal_chol, eval_chol, mid, trials, 5);
  // Random turntable errors at every position (the simulator's positioning noise and bearing
  // play, of its default size), on top of the reading noise.
  const StandNoise stand{0.0008, 0.002, 0.0002};
  check_monte_carlo(balcal::eabc_mean_design<double>(0.612), sensor, cal_chol, eval_chol, near,
                    trials, 6, stand);
  check_monte_carlo(balcal::abc_design<double>(1.206), sensor, cal_chol, eval_chol, mid, trials, 7,
                    stand);
}

TEST_CASE("sweep statistics agree with a Monte Carlo of whole sweeps",
          "[error_model][monte_carlo][heavy]") {
  // One run = one calibration and one 73-point sweep 0°..360°; the prediction is E[s²] of the
  // sample variance over the sweep and the σ of the sweep mean. Both protocols: new evaluation
  // readings, and the paper's (calibration positions taken from the evaluated sweep).
  const AffineSensorModel<double> sensor = test_sensor(22);
  const double sigma = 2e-5;  // V per axis, every reading
  const balcal::ReadingNoise<double> noise = balcal::ReadingNoise<double>::isotropic(sigma, sigma);
  std::array<double, 73> toolfaces{};
  for (int k = 0; k < 73; ++k) toolfaces[k] = 5.0 * k;
  constexpr int trials = 10000;

  for (const balcal::ReadingSharing sharing :
       {balcal::ReadingSharing::independent, balcal::ReadingSharing::same_sweep}) {
    for (const Design<double>& d :
         {balcal::eabc_mean_design<double>(1.206), balcal::abc_design<double>(1.206)}) {
      INFO("design " << d.name
                     << (sharing == balcal::ReadingSharing::same_sweep ? " same sweep"
                                                                       : " independent"));
      const double ic = 1.206;
      const auto lin = balcal::linearize_design(d, sensor);
      REQUIRE(lin.ok());
      const balcal::ErrorPredictor<double> predictor(*lin.sensitivity, sensor, noise, {}, sharing);
      const balcal::SweepPrediction<double> pred = predictor.sweep(ic, toolfaces);
      REQUIRE(pred.toolface.count == 73);

      // The sweep index of each design position (every design toolface is on the 5° grid).
      std::array<int, balcal::max_design_positions> index{};
      for (int j = 0; j < d.position_count; ++j)
        index[j] = static_cast<int>(std::lround(d.positions[j].toolface_deg / 5.0));

      NormalRng rng(99);
      int failed = 0;
      balcal::SeriesAccumulator<double> var_t, mean_t;
      std::array<Vec3, 73> sweep{};
      balcal::PositionVectors<double> r = readings_of(d, sensor);
      for (int n = 0; n < trials; ++n) {
        for (int k = 0; k < 73; ++k)
          sweep[k] = sensor.reading_deg(ic, toolfaces[k]) + sigma * rng.normal3();
        for (int j = 0; j < d.position_count; ++j) {
          r.values[j] = sharing == balcal::ReadingSharing::same_sweep
                            ? sweep[index[j]]
                            : Vec3(sensor.reading_deg(ic, d.positions[j].toolface_deg) +
                                   sigma * rng.normal3());
        }
        const auto c = balcal::calibrate(d, r.span());
        if (!c.ok()) {
          ++failed;
          continue;
        }
        balcal::ErrorAccumulator<double> acc;
        for (int k = 0; k < 73; ++k)
          acc.add(ic, toolfaces[k],
                  balcal::solve_attitude_deg<double>(c.correction->apply(sweep[k])));
        const auto st = acc.result().toolface_error_deg;
        var_t.add(st.std_dev * st.std_dev);
        mean_t.add(st.mean);
      }
      REQUIRE(failed == 0);
      const auto v = var_t.result();
      const auto m = mean_t.result();
      const double predicted_var = pred.toolface.std_dev_deg * pred.toolface.std_dev_deg;
      INFO("E[s_T^2] predicted " << predicted_var << " MC " << v.mean << " (se "
                                 << v.std_dev / std::sqrt(trials) << "); sigma of aver predicted "
                                 << pred.toolface.mean_sigma_deg << " MC " << m.std_dev);
      CHECK(std::abs(v.mean - predicted_var) < 3 * v.std_dev / std::sqrt(trials));
      CHECK(std::abs(m.std_dev / pred.toolface.mean_sigma_deg - 1) < 3 / std::sqrt(2.0 * trials));
      CHECK(std::abs(m.mean - pred.toolface.systematic_mean_deg) <
            3 * pred.toolface.mean_sigma_deg / std::sqrt(trials));
    }
  }
}

namespace {

/// The simulator's geometry (src/sim/simulate.hpp) exactly: g = R_z(T)·tilt(θ)·R_y(I)·e_z.
Vec3 tilted_gravity(double i_deg, double t_deg, double tx, double ty) {
  const Vec3 theta(tx, ty, 0);
  const Mat3 tilt = theta.norm() > 0
                        ? Eigen::AngleAxisd(theta.norm(), theta / theta.norm()).toRotationMatrix()
                        : Mat3::Identity();
  const Mat3 rz = Eigen::AngleAxisd(balcal::deg_to_rad(t_deg), Vec3::UnitZ()).toRotationMatrix();
  const Mat3 ry = Eigen::AngleAxisd(balcal::deg_to_rad(i_deg), Vec3::UnitY()).toRotationMatrix();
  return rz * tilt * ry * Vec3::UnitZ();
}

}  // namespace

TEST_CASE("systematic error patterns match the exact perturbed chain to first order",
          "[error_model]") {
  const AffineSensorModel<double> sensor = test_sensor(31);
  struct Pattern {
    std::string name;
    balcal::SystematicErrors<double> unit;  // amplitude 1 of the pattern
  };
  std::vector<Pattern> patterns;
  {
    balcal::SystematicErrors<double> e;
    e.calibration_bias_change = Vec3(1, -0.5, 0.3);
    patterns.push_back({"calibration bias", e});
  }
  {
    balcal::SystematicErrors<double> e;
    e.evaluation_bias_change = Vec3(-0.2, 1, 0.7);
    patterns.push_back({"evaluation bias", e});
  }
  {
    balcal::SystematicErrors<double> e;
    e.calibration_inclination_offset_deg = 1;
    patterns.push_back({"turntable inclination offset", e});
  }
  {
    balcal::SystematicErrors<double> e;
    e.calibration_toolface_offset_deg = 1;
    patterns.push_back({"turntable toolface offset", e});
  }
  for (const int harmonic : {0, 1, 2, -1}) {
    balcal::SystematicErrors<double> e;
    e.wobble_deg = 1;
    e.wobble_harmonic = harmonic;
    e.wobble_phase_deg = 30;
    patterns.push_back({"wobble harmonic " + std::to_string(harmonic), e});
  }

  for (const Design<double>& d :
       {balcal::eabc_mean_design<double>(1.206), balcal::abc_design<double>(0.612),
        balcal::ls_design<double>(1.998), balcal::tc_design<double>()}) {
    const auto lin = balcal::linearize_design(d, sensor);
    REQUIRE(lin.ok());
    for (const Pattern& pat : patterns) {
      INFO("design " << d.name << ", " << pat.name);
      const balcal::ErrorPredictor<double> predictor(*lin.sensitivity, sensor, {}, pat.unit);
      // The exact chain with amplitude e: readings of the perturbed truth, calibrate, solve.
      const auto solved = [&](double e, double i, double t) {
        const balcal::SystematicErrors<double>& u = pat.unit;
        const auto truth = [&](double pi, double pt, bool wobble) {
          double tx = 0, ty = 0;
          if (wobble && u.wobble_deg != 0) {
            const double phi = balcal::deg_to_rad(u.wobble_harmonic * pt + u.wobble_phase_deg);
            tx = e * balcal::deg_to_rad(u.wobble_deg) * std::cos(phi);
            ty = e * balcal::deg_to_rad(u.wobble_deg) * std::sin(phi);
          }
          return tilted_gravity(pi, pt, tx, ty);
        };
        balcal::PositionVectors<double> r;
        r.count = d.position_count;
        for (int j = 0; j < d.position_count; ++j) {
          const auto& p = d.positions[j];
          const Vec3 g = truth(p.inclination_deg + e * u.calibration_inclination_offset_deg,
                               p.toolface_deg + e * u.calibration_toolface_offset_deg,
                               u.wobble_at_calibration);
          r.values[j] = sensor.reading(g) + e * u.calibration_bias_change;
        }
        const auto c = balcal::calibrate(d, r.span());
        const Vec3 M =
            sensor.reading(truth(i, t, u.wobble_at_evaluation)) + e * u.evaluation_bias_change;
        return attitude_rad(c.correction->apply(M), balcal::deg_to_rad(t));
      };
      RelErr err;
      for (const double i : eval_inclinations) {
        for (const double t : {0.0, 37.0, 90.0, 163.0, 270.0}) {
          const balcal::PointPrediction<double> p = predictor.point(i, t);
          const Eigen::Vector2d fd = derivative([&](double e) { return solved(e, i, t); }, 1e-4);
          err.add(Eigen::Vector2d(balcal::deg_to_rad(p.systematic.inclination_deg),
                                  balcal::deg_to_rad(p.systematic.toolface_deg)),
                  fd);
        }
      }
      // A tilt fixed in the tool (harmonic −1) is a rotation of the sensor frame, which the
      // calibration almost absorbs (response ≈ 1e-6 rad per degree): relative to 1e-4 rad there.
      INFO("max error " << err.max_err << " rad, max response " << err.max_ref << " rad per unit");
      CHECK(err.max_err < 1e-6 * std::max(err.max_ref, 1e-4));
    }
  }
}

TEST_CASE("nominal error: exact for an affine sensor at Ic, TC keeps its bias error",
          "[error_model]") {
  const AffineSensorModel<double> sensor = test_sensor(41);
  const auto eabc = balcal::linearize_design(balcal::eabc_mean_design<double>(1.206), sensor);
  const auto tc = balcal::linearize_design(balcal::tc_design<double>(), sensor);
  REQUIRE(eabc.ok());
  REQUIRE(tc.ok());
  const balcal::ErrorPredictor<double> pe(*eabc.sensitivity, sensor, {});
  const balcal::ErrorPredictor<double> pt(*tc.sensitivity, sensor, {});
  for (const double t : {0.0, 90.0, 200.0}) {
    CHECK(std::abs(pe.point(1.206, t).toolface_error_deg) < 1e-9);
    CHECK(std::abs(pe.point(1.206, t).inclination_error_deg) < 1e-9);
    // TC: the solve of the unperturbed correction, directly.
    const Vec3 G = tc.sensitivity->correction().apply(sensor.reading_deg(1.206, t));
    const auto a = balcal::solve_attitude_deg<double>(G);
    const auto p = pt.point(1.206, t);
    CHECK(p.toolface_error_deg ==
          Approx(balcal::toolface_error_deg(a.toolface_deg, t)).margin(1e-12));
    CHECK(std::abs(p.toolface_error_deg) > 0.05);  // a 5 mg-class bias near vertical
  }
  // Undefined toolface: NaN sigma with the status.
  // A reading that the EABC matrix corrects to exactly vertical.
  const Vec3 up = eabc.sensitivity->correction().matrix().inverse() * Vec3(0, 0, 5);
  const auto s = eabc.sensitivity->attitude_sensitivity(up);
  CHECK(s.status == balcal::AttitudeStatus::toolface_undefined);
  const auto sig = balcal::attitude_sigma(s, balcal::ReadingNoise<double>::isotropic(1e-5, 1e-5));
  CHECK(std::isnan(sig.toolface_deg));
}
