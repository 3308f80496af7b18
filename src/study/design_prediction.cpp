#include "study/design_prediction.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <span>

#include <fmt/format.h>

#include "io/input_error.hpp"

namespace balcal::app {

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

std::string describe_failure(const balcal::SensitivityResult<double>& r) {
  return describe_calibration_failure(r.status, r.group, r.position, r.figure);
}

}  // namespace

StudyPrediction predict_study(const StudyConfig& config, const StudyLayout& layout) {
  const balcal::AffineSensorModel<double> sensor = accelerometer_model(config.model).affine();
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
    std::array<Eigen::Matrix3d, balcal::max_design_positions> cal_cov;
    for (std::size_t j = 0; j < k.session_positions.size(); ++j)
      cal_cov[j] = cov[static_cast<std::size_t>(k.session_positions[j])];
    const std::span<const Eigen::Matrix3d> cal_cov_span(cal_cov.data(), k.session_positions.size());
    balcal::SeriesPredictionAccumulator<double> inc;
    balcal::SeriesPredictionAccumulator<double> tf;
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
        s.share_evaluation_reading(static_cast<int>(shared - k.session_positions.begin()));
        eval_cov.setZero();
      }
      const double toolface = layout.toolfaces_deg[t];
      inc.add(s.solved.inclination_deg - inclination, s, 0, cal_cov_span, eval_cov);
      tf.add(balcal::toolface_error_deg(s.solved.toolface_deg, toolface), s, 1, cal_cov_span,
             eval_cov);
    }
    f.inclination = inc.result(cal_cov_span);
    f.toolface = tf.result(cal_cov_span);
    out.cells.push_back(f);
  }
  return out;
}

}  // namespace balcal::app
