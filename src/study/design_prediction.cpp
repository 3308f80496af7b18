#include "study/design_prediction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "io/input_error.hpp"

namespace balcal::app {

balcal::AffineSensorModel<double> affine_sensor(const SensorModel& model) {
  Eigen::Matrix3d axes;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d row = Eigen::Vector3d::Unit(i);
    for (int j = 0; j < 3; ++j) {
      if (j != i)
        row(j) += 1e-3 *
                  model.misalignment_mrad[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    }
    axes.row(i) = row.normalized().transpose();
  }
  balcal::AffineSensorModel<double> s;
  Eigen::Vector3d scale;
  for (int i = 0; i < 3; ++i) {
    scale(i) = 1 + 1e-6 * model.scale_error_ppm[static_cast<std::size_t>(i)];
    s.b(i) = model.sensitivity_v_per_g * 1e-3 * model.bias_mg[static_cast<std::size_t>(i)];
  }
  s.K = model.sensitivity_v_per_g * scale.asDiagonal() * axes;
  return s;
}

double rounding_variance(double step_v, double noise_v, int readings) noexcept {
  if (!(step_v > 0) || readings < 1) return 0;
  // ρ = (6/π²)·Σ_k exp(−a·k²)/k²; the tail beyond K is below exp(−a·K²)/K and is added as that
  // bound (exact to 1/K² when a → 0, where ρ → 1).
  constexpr double pi2 = std::numbers::pi * std::numbers::pi;
  const double r = noise_v / step_v;
  const double a = 4 * pi2 * r * r;
  constexpr int max_terms = 4000;
  double sum = 0;
  int k = 1;
  for (; k <= max_terms; ++k) {
    const double term = std::exp(-a * k * k) / (static_cast<double>(k) * k);
    sum += term;
    if (term < 1e-18) break;
  }
  if (k > max_terms) sum += std::exp(-a * max_terms * max_terms) / max_terms;
  const double rho = std::min(1.0, 6 / pi2 * sum);
  const double n = readings;
  return step_v * step_v / 12 * (1 + (n - 1) * rho) / n;
}

balcal::ReadingNoise<double> reading_noise(const SensorModel& model, int readings_per_position) {
  const double sigma = 1e-6 * model.noise_uv_rms;
  const double q = model.output_decimals >= 0 ? std::pow(10.0, -model.output_decimals) : 0.0;
  const double n = std::max(readings_per_position, 1);
  const double var = sigma * sigma / n + rounding_variance(q, sigma, readings_per_position);
  balcal::ReadingNoise<double> noise;
  noise.calibration = var * Eigen::Matrix3d::Identity();
  noise.evaluation = noise.calibration;
  noise.inclination_positioning_deg = model.inclination_positioning_noise_deg;
  noise.toolface_positioning_deg = model.toolface_positioning_noise_deg;
  noise.axis_play_deg = model.axis_play_deg;
  return noise;
}

std::vector<Eigen::Vector3d> noise_free_session(const SensorModel& model,
                                                const StudyLayout& layout) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(layout.positions.size());
  for (const NominalPosition& p : layout.positions) {
    const TrueAttitude truth =
        true_attitude(model, p.inclination_deg, p.toolface_deg, TurntableDeviation{});
    out.push_back(sensor_output_v(model, truth.gravity_g));
  }
  return out;
}

namespace {

using Row = balcal::GradientRow<double>;

/// The sums of one angle's series over a sweep that make its SeriesForecast (what
/// ErrorPredictor's detail::SeriesPredictionAccumulator keeps, with per-position
/// covariances given by session index).
struct SeriesForecastSums {
  int n = 0;
  double sum = 0;
  double sum_sq = 0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  std::vector<Row> sum_a;   // Σ_k a_kj per design position j
  double sum_cal_var = 0;   // Σ_k Σ_j a_kj·Σ_j·a_kjᵀ
  double sum_eval_var = 0;  // Σ_k e_k

  explicit SeriesForecastSums(std::size_t positions) : sum_a(positions, Row::Zero()) {}

  void add(double systematic_deg, const balcal::AttitudeSensitivity<double>& s, int row,
           const std::vector<int>& session_positions, const std::vector<Eigen::Matrix3d>& cov,
           const Eigen::Matrix3d& eval_cov) {
    ++n;
    sum += systematic_deg;
    sum_sq += systematic_deg * systematic_deg;
    min = std::min(min, systematic_deg);
    max = std::max(max, systematic_deg);
    for (std::size_t j = 0; j < sum_a.size(); ++j) {
      const Row a = s.calibration[j].row(row);
      sum_a[j] += a;
      sum_cal_var += a * cov[static_cast<std::size_t>(session_positions[j])] * a.transpose();
    }
    const Row e = s.evaluation.row(row);
    sum_eval_var += e * eval_cov * e.transpose();
  }

  [[nodiscard]] SeriesForecast result(const std::vector<int>& session_positions,
                                      const std::vector<Eigen::Matrix3d>& cov) const {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    const auto deg = [](double var_rad2) {
      return balcal::rad_to_deg(std::sqrt(std::max(var_rad2, 0.0)));
    };
    SeriesForecast r;
    if (n < 2) {
      r.systematic_mean_deg = n == 1 ? sum : nan;
      r.systematic_pp_deg = n == 1 ? 0 : nan;
      r.systematic_sd_deg = r.noise_sd_deg = r.std_dev_deg = r.mean_sigma_deg =
          r.point_sigma_rms_deg = nan;
      return r;
    }
    const double nn = n;
    const double mean = sum / nn;
    r.systematic_mean_deg = mean;
    r.systematic_pp_deg = max - min;
    const double sys_var = std::max(sum_sq - nn * mean * mean, 0.0) / (nn - 1);
    r.systematic_sd_deg = std::sqrt(sys_var);
    double mean_cal_var = 0;
    for (std::size_t j = 0; j < sum_a.size(); ++j) {
      const Row abar = sum_a[j] / nn;
      mean_cal_var += abar * cov[static_cast<std::size_t>(session_positions[j])] * abar.transpose();
    }
    const double noise_var =
        std::max(sum_cal_var - nn * mean_cal_var, 0.0) / (nn - 1) + sum_eval_var / nn;
    r.noise_sd_deg = deg(noise_var);
    r.std_dev_deg = std::sqrt(sys_var + r.noise_sd_deg * r.noise_sd_deg);
    r.mean_sigma_deg = deg(mean_cal_var + sum_eval_var / (nn * nn));
    r.point_sigma_rms_deg = deg((sum_cal_var + sum_eval_var) / nn);
    return r;
  }
};

std::string describe_failure(const balcal::SensitivityResult<double>& r) {
  return describe_calibration_failure(r.status, r.group, r.position, r.figure);
}

}  // namespace

StudyPrediction predict_study(const StudyConfig& config, const StudyLayout& layout) {
  const balcal::AffineSensorModel<double> sensor = affine_sensor(config.model);
  const balcal::ReadingNoise<double> noise =
      reading_noise(config.model, config.plan.readings_per_position);
  const std::vector<Eigen::Vector3d> readings = noise_free_session(config.model, layout);

  std::vector<Eigen::Matrix3d> cov;
  cov.reserve(layout.positions.size());
  for (const NominalPosition& p : layout.positions) {
    cov.push_back(noise.calibration + balcal::position_noise_covariance(sensor, p.inclination_deg,
                                                                        p.toolface_deg, noise));
  }

  StudyPrediction out;
  std::vector<balcal::DesignSensitivity<double>> models;
  models.reserve(layout.calibrations.size());
  for (const StudyCalibration& k : layout.calibrations) {
    std::vector<Eigen::Vector3d> s;
    for (const int i : k.session_positions) s.push_back(readings[static_cast<std::size_t>(i)]);
    const auto lin =
        balcal::linearize_design<double>(k.design, std::span<const Eigen::Vector3d>(s));
    if (!lin.ok()) {
      throw InputError("calibration_inclinations_deg", 0, "",
                       fmt::format("{} at Ic = {}° cannot calibrate: {}", method_name(k.method),
                                   k.calibration_inclination_deg, describe_failure(lin)));
    }
    models.push_back(*lin.sensitivity);

    CalibrationGeometry g;
    const balcal::Correction<double>& c = lin.sensitivity->correction();
    for (int q = 0; q < c.group_count(); ++q) {
      Eigen::Matrix3d w;
      for (int col = 0; col < 3; ++col) {
        const auto& p = k.design.positions[static_cast<std::size_t>(
            k.design.groups[static_cast<std::size_t>(q)][static_cast<std::size_t>(col)])];
        w.col(col) = balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg);
      }
      g.groups.push_back(
          {std::abs(w.determinant()), c.group_relative_det(q), c.group_condition(q)});
    }
    g.condition = c.condition();
    out.calibrations.push_back(std::move(g));
  }

  const std::vector<double>& sets = config.plan.set_inclinations_deg;
  for (const StudyCell& cell : layout.cells) {
    const StudyCalibration& k = layout.calibrations[cell.calibration];
    const balcal::DesignSensitivity<double>& model = models[cell.calibration];
    const std::size_t positions = k.session_positions.size();
    SeriesForecastSums inc(positions);
    SeriesForecastSums tf(positions);
    CellForecast f;
    const double inclination = sets[cell.set];
    for (std::size_t t = 0; t < layout.toolfaces_deg.size(); ++t) {
      const int index = cell.sweep_begin + static_cast<int>(t);
      balcal::AttitudeSensitivity<double> s =
          model.attitude_sensitivity(readings[static_cast<std::size_t>(index)]);
      if (s.status != balcal::AttitudeStatus::ok) continue;
      Eigen::Matrix3d eval_cov = cov[static_cast<std::size_t>(index)];
      const auto shared = std::find(k.session_positions.begin(), k.session_positions.end(), index);
      if (shared != k.session_positions.end()) {  // this sweep point is a calibration reading
        s.calibration[static_cast<std::size_t>(shared - k.session_positions.begin())] +=
            s.evaluation;
        s.evaluation.setZero();
        eval_cov.setZero();
      }
      ++f.count;
      const double toolface = layout.toolfaces_deg[t];
      inc.add(s.solved.inclination_deg - inclination, s, 0, k.session_positions, cov, eval_cov);
      tf.add(balcal::toolface_error_deg(s.solved.toolface_deg, toolface), s, 1, k.session_positions,
             cov, eval_cov);
    }
    f.inclination = inc.result(k.session_positions, cov);
    f.toolface = tf.result(k.session_positions, cov);
    out.cells.push_back(f);
  }
  return out;
}

}  // namespace balcal::app
