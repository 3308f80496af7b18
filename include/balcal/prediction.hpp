#pragma once
/// \file prediction.hpp
/// Error predictions of a calibration design for a sensor and an error budget: the first-order
/// error model (error_model.hpp) bound to a true sensor (sensor.hpp), its reading noise and its
/// systematic errors (docs/error-model.md).
///
/// Intended use, cheap per method and calibration inclination:
///   1. `linearize_design(design, sensor)` once per design (one calibrate() plus 3×3 inverses);
///   2. `ErrorPredictor(sensitivity, sensor, noise, systematic)` once per error budget;
///   3. `predictor.point(I, T)` or `predictor.sweep(I, toolfaces)` per evaluation attitude —
///      O(positions) flops per point, no heap, no exceptions.
/// SeriesPredictionAccumulator gives the sweep statistics of readings and covariances computed
/// elsewhere (e.g. a simulator's exact noise-free readings).
///
/// Units: angles in degrees; readings and covariances in the raw unit of the readings (squared
/// for covariances).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>

#include "balcal/angles.hpp"
#include "balcal/design.hpp"
#include "balcal/error_model.hpp"
#include "balcal/sensor.hpp"
#include "balcal/stats.hpp"
#include "balcal/types.hpp"

namespace balcal {

/// Where the evaluation readings come from.
enum class ReadingSharing {
  independent,  ///< every evaluation reading is a new reading (the fixed-Ic protocol)
  /// The paper's protocol: the calibration positions are taken from the evaluated sweep, so an
  /// evaluation point at a design position (same I and T within 1e-6°) IS that calibration
  /// reading: its noise is the calibration noise of that position and its systematic
  /// perturbation that position's.
  same_sweep,
};

/// The prediction at one evaluation attitude, degrees.
template <class Scalar>
struct PointPrediction {
  AttitudeStatus status = AttitudeStatus::ok;  ///< of the unperturbed solve
  /// Error of the unperturbed calibration, exact (not linearised): solved − reference. Non-zero
  /// e.g. for TC with a biased sensor, or for a balance design away from its Ic.
  Scalar nominal_inclination_error_deg = 0;
  Scalar nominal_toolface_error_deg = 0;
  /// First-order error from the SystematicErrors.
  AttitudeError<Scalar> systematic{};
  /// nominal + systematic.
  Scalar inclination_error_deg = 0;
  Scalar toolface_error_deg = 0;
  /// Random part.
  AttitudeSigma<Scalar> sigma{};
  /// same_sweep: the design position this evaluation reading is; −1 otherwise.
  int shared_position = -1;
};

/// Prediction of one angle's error statistics over a sweep, degrees, as the paper's tables
/// compute them from one calibration and one sweep (dT over the points with a defined toolface).
template <class Scalar>
struct SeriesPrediction {
  int count = 0;                           ///< points in the series (NaN figures when < 2)
  Scalar systematic_mean_deg = 0;          ///< mean over the sweep of the deterministic error
  Scalar systematic_peak_to_peak_deg = 0;  ///< its max − min
  Scalar systematic_std_dev_deg = 0;       ///< its sample σ (N − 1)
  /// sqrt(E[s²]) of the noise part, s² the sample variance over the sweep of one run: the
  /// calibration noise is common to the sweep, the evaluation noise independent per point:
  ///   E[s²] = Σ_k Σ_j (a_kj − ā_j)·Σ_j·(a_kj − ā_j)ᵀ/(N − 1) + Σ_k e_k/N,   e_k =
  ///   A_M,k·Σ_M,k·A_M,kᵀ,
  /// a_kj the row of point k for calibration position j, Σ_j that position's covariance (reading
  /// noise plus its turntable noise), Σ_M,k the evaluation reading's.
  Scalar noise_std_dev_deg = 0;
  /// sqrt(systematic_std_dev² + noise_std_dev²): the expected (RMS) sample σ of one run.
  Scalar std_dev_deg = 0;
  /// σ of the sweep mean (aver) from run to run: sqrt(Σ_j ā_j·Σ_j·ā_jᵀ + Σ_k e_k/N²).
  Scalar mean_sigma_deg = 0;
  /// sqrt(mean over the points of σ_k²): the pointwise σ of attitude_sigma(), RMS over the sweep.
  Scalar point_sigma_rms_deg = 0;
};

/// SeriesPrediction for dI and dT over one sweep.
template <class Scalar>
struct SweepPrediction {
  SeriesPrediction<Scalar> inclination{};
  SeriesPrediction<Scalar> toolface{};
  int point_count = 0;               ///< points given
  int toolface_undefined_count = 0;  ///< points left out of the dT series (and of dI when not ok)
};

/// Accumulates the SeriesPrediction of one angle over a sweep, point by point (the sums its
/// formulas need: of the deterministic error, its square, and of each point's sensitivity rows
/// and variances). What ErrorPredictor::sweep() uses; for readings and covariances computed
/// elsewhere, e.g. a simulator's exact noise-free readings. Fixed size, no heap.
template <class Scalar>
class SeriesPredictionAccumulator {
 public:
  /// Adds one point: its deterministic error, degrees; its sensitivity `s` (row 0 of each
  /// SensitivityRows is dI's, row 1 dT's: `row`); the covariance of every calibration reading
  /// (raw units², at least s.position_count entries) and that of the evaluation reading.
  void add(Scalar systematic_deg, const AttitudeSensitivity<Scalar>& s, int row,
           std::span<const Matrix3<Scalar>> calibration_cov,
           const Matrix3<Scalar>& evaluation_cov) noexcept;

  /// The prediction of the points added; calibration_cov as in add(), one entry per calibration
  /// position.
  [[nodiscard]] SeriesPrediction<Scalar> result(
      std::span<const Matrix3<Scalar>> calibration_cov) const noexcept;

 private:
  int n_ = 0;
  Scalar sum_ = 0;
  Scalar sum_sq_ = 0;
  Scalar min_ = std::numeric_limits<Scalar>::infinity();
  Scalar max_ = -std::numeric_limits<Scalar>::infinity();
  std::array<GradientRow<Scalar>, max_design_positions> sum_a_{};  ///< Σ_k a_kj
  Scalar sum_cal_var_ = 0;   ///< Σ_k Σ_j a_kj·Σ_j·a_kjᵀ
  Scalar sum_eval_var_ = 0;  ///< Σ_k e_k
};

/// Binds a linearised design to a true sensor, reading noise and systematic errors, and predicts
/// errors at evaluation attitudes. The calibration perturbation and the covariance of every
/// calibration position (reading noise plus position_noise_covariance()) are computed once, here;
/// each evaluation reading gets the evaluation covariance plus its own turntable noise.
template <class Scalar>
class ErrorPredictor {
 public:
  /// Precondition: `sensitivity` was linearised at design_readings(design, sensor) (or readings
  /// close to them); its copy is kept.
  ErrorPredictor(const DesignSensitivity<Scalar>& sensitivity,
                 const AffineSensorModel<Scalar>& sensor, const ReadingNoise<Scalar>& noise,
                 const SystematicErrors<Scalar>& errors = {},
                 ReadingSharing sharing = ReadingSharing::independent) noexcept;

  /// Prediction at the nominal evaluation attitude (I, T), degrees.
  [[nodiscard]] PointPrediction<Scalar> point(Scalar inclination_deg,
                                              Scalar toolface_deg) const noexcept;

  /// Prediction of the statistics of one sweep at inclination I over the given toolfaces
  /// (e.g. the paper's 73 points 0°, 5°, …, 360°), degrees. Sector rule: each point uses the
  /// sector of its unperturbed reading; at a sector boundary the true error switches between two
  /// sectors' and is not linear (a simulation, not this first-order model, gives it there).
  [[nodiscard]] SweepPrediction<Scalar> sweep(Scalar inclination_deg,
                                              std::span<const Scalar> toolfaces_deg) const noexcept;

  [[nodiscard]] const DesignSensitivity<Scalar>& sensitivity() const noexcept {
    return sensitivity_;
  }
  [[nodiscard]] const PositionVectors<Scalar>& calibration_perturbation() const noexcept {
    return cal_dm_;
  }

 private:
  /// The sensitivity at (I, T) with a shared reading folded into its calibration row.
  struct Evaluated {
    AttitudeSensitivity<Scalar> sens;
    Vector3<Scalar> eval_dm;
    Matrix3<Scalar> eval_cov;
    int shared = -1;
  };
  [[nodiscard]] Evaluated evaluate(Scalar inclination_deg, Scalar toolface_deg) const noexcept;

  DesignSensitivity<Scalar> sensitivity_;
  AffineSensorModel<Scalar> sensor_;
  ReadingNoise<Scalar> noise_;
  SystematicErrors<Scalar> errors_;
  ReadingSharing sharing_;
  PositionVectors<Scalar> cal_dm_;
  std::array<Matrix3<Scalar>, max_design_positions> cal_cov_{};  ///< per calibration position
};

// ---------------------------------------------------------------------------------------------
// Implementation.

template <class Scalar>
ErrorPredictor<Scalar>::ErrorPredictor(const DesignSensitivity<Scalar>& sensitivity,
                                       const AffineSensorModel<Scalar>& sensor,
                                       const ReadingNoise<Scalar>& noise,
                                       const SystematicErrors<Scalar>& errors,
                                       ReadingSharing sharing) noexcept
    : sensitivity_(sensitivity),
      sensor_(sensor),
      noise_(noise),
      errors_(errors),
      sharing_(sharing),
      cal_dm_(balcal::calibration_perturbation(sensitivity.design(), sensor, errors)) {
  const Design<Scalar>& d = sensitivity_.design();
  for (int j = 0; j < d.position_count; ++j) {
    cal_cov_[j] =
        noise_.calibration + position_noise_covariance(sensor_, d.positions[j].inclination_deg,
                                                       d.positions[j].toolface_deg, noise_);
  }
}

template <class Scalar>
typename ErrorPredictor<Scalar>::Evaluated ErrorPredictor<Scalar>::evaluate(
    Scalar inclination_deg, Scalar toolface_deg) const noexcept {
  Evaluated e;
  if (sharing_ == ReadingSharing::same_sweep) {
    const Design<Scalar>& d = sensitivity_.design();
    for (int j = 0; j < d.position_count; ++j) {
      const Position<Scalar>& p = d.positions[j];
      if (std::abs(p.inclination_deg - inclination_deg) <= Scalar(1e-6) &&
          std::abs(wrap_deg_180(p.toolface_deg - toolface_deg)) <= Scalar(1e-6)) {
        e.shared = j;
        break;
      }
    }
  }
  // A shared evaluation reading is the calibration reading itself (its noise-free value and
  // its perturbation); otherwise a new reading of the sensor.
  const Vector3<Scalar> m = e.shared >= 0 ? sensitivity_.reading(e.shared)
                                          : sensor_.reading_deg(inclination_deg, toolface_deg);
  e.sens = sensitivity_.attitude_sensitivity(m);
  e.eval_dm = evaluation_perturbation(sensor_, inclination_deg, toolface_deg, errors_);
  e.eval_cov =
      noise_.evaluation + position_noise_covariance(sensor_, inclination_deg, toolface_deg, noise_);
  if (e.shared >= 0) {
    e.sens.share_evaluation_reading(e.shared);
    e.eval_dm.setZero();
    e.eval_cov.setZero();
  }
  return e;
}

template <class Scalar>
PointPrediction<Scalar> ErrorPredictor<Scalar>::point(Scalar inclination_deg,
                                                      Scalar toolface_deg) const noexcept {
  constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Evaluated e = evaluate(inclination_deg, toolface_deg);
  PointPrediction<Scalar> p;
  p.status = e.sens.status;
  p.shared_position = e.shared;
  p.nominal_inclination_error_deg =
      e.sens.solved.inclination_valid() ? e.sens.solved.inclination_deg - inclination_deg : nan;
  p.nominal_toolface_error_deg = e.sens.solved.toolface_valid()
                                     ? toolface_error_deg(e.sens.solved.toolface_deg, toolface_deg)
                                     : nan;
  p.systematic = first_order_error(e.sens, cal_dm_.span(), e.eval_dm);
  p.inclination_error_deg = p.nominal_inclination_error_deg + p.systematic.inclination_deg;
  p.toolface_error_deg = p.nominal_toolface_error_deg + p.systematic.toolface_deg;
  p.sigma = attitude_sigma(e.sens,
                           std::span<const Matrix3<Scalar>>(
                               cal_cov_.data(), static_cast<std::size_t>(e.sens.position_count)),
                           e.eval_cov);
  return p;
}

template <class Scalar>
void SeriesPredictionAccumulator<Scalar>::add(Scalar systematic_deg,
                                              const AttitudeSensitivity<Scalar>& s, int row,
                                              std::span<const Matrix3<Scalar>> calibration_cov,
                                              const Matrix3<Scalar>& evaluation_cov) noexcept {
  if (n_ == 0) {
    for (int j = 0; j < s.position_count; ++j) sum_a_[j].setZero();
  }
  ++n_;
  sum_ += systematic_deg;
  sum_sq_ += systematic_deg * systematic_deg;
  min_ = std::min(min_, systematic_deg);
  max_ = std::max(max_, systematic_deg);
  for (int j = 0; j < s.position_count; ++j) {
    const GradientRow<Scalar> a = s.calibration[j].row(row);
    sum_a_[j] += a;
    sum_cal_var_ += a * calibration_cov[static_cast<std::size_t>(j)] * a.transpose();
  }
  const GradientRow<Scalar> e = s.evaluation.row(row);
  sum_eval_var_ += e * evaluation_cov * e.transpose();
}

template <class Scalar>
SeriesPrediction<Scalar> SeriesPredictionAccumulator<Scalar>::result(
    std::span<const Matrix3<Scalar>> calibration_cov) const noexcept {
  constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  SeriesPrediction<Scalar> r;
  r.count = n_;
  if (n_ < 2) {
    r.systematic_mean_deg = n_ == 1 ? sum_ : nan;
    r.systematic_peak_to_peak_deg = n_ == 1 ? Scalar(0) : nan;
    r.systematic_std_dev_deg = r.noise_std_dev_deg = r.std_dev_deg = r.mean_sigma_deg =
        r.point_sigma_rms_deg = nan;
    return r;
  }
  const Scalar nn = static_cast<Scalar>(n_);
  const Scalar mean = sum_ / nn;
  r.systematic_mean_deg = mean;
  r.systematic_peak_to_peak_deg = max_ - min_;
  const Scalar sys_var = std::max(sum_sq_ - nn * mean * mean, Scalar(0)) / (nn - Scalar(1));
  r.systematic_std_dev_deg = std::sqrt(sys_var);
  Scalar mean_cal_var = 0;  // āᵀ·Σ_cal·ā
  const int positions = static_cast<int>(calibration_cov.size());
  for (int j = 0; j < positions; ++j) {
    const GradientRow<Scalar> abar = sum_a_[j] / nn;
    mean_cal_var += abar * calibration_cov[static_cast<std::size_t>(j)] * abar.transpose();
  }
  const Scalar noise_var =
      std::max(sum_cal_var_ - nn * mean_cal_var, Scalar(0)) / (nn - Scalar(1)) + sum_eval_var_ / nn;
  r.noise_std_dev_deg = detail::sqrt_rad_to_deg(noise_var);
  r.std_dev_deg = std::sqrt(sys_var + r.noise_std_dev_deg * r.noise_std_dev_deg);
  r.mean_sigma_deg = detail::sqrt_rad_to_deg(mean_cal_var + sum_eval_var_ / (nn * nn));
  r.point_sigma_rms_deg = detail::sqrt_rad_to_deg((sum_cal_var_ + sum_eval_var_) / nn);
  return r;
}

template <class Scalar>
SweepPrediction<Scalar> ErrorPredictor<Scalar>::sweep(
    Scalar inclination_deg, std::span<const Scalar> toolfaces_deg) const noexcept {
  const std::span<const Matrix3<Scalar>> cal_cov(
      cal_cov_.data(), static_cast<std::size_t>(sensitivity_.position_count()));
  SeriesPredictionAccumulator<Scalar> inc;
  SeriesPredictionAccumulator<Scalar> tf;
  SweepPrediction<Scalar> out;
  for (const Scalar t : toolfaces_deg) {
    ++out.point_count;
    const Evaluated e = evaluate(inclination_deg, t);
    if (e.sens.status != AttitudeStatus::ok || !(inclination_deg > Scalar(0))) {
      ++out.toolface_undefined_count;
      continue;
    }
    const AttitudeError<Scalar> sys = first_order_error(e.sens, cal_dm_.span(), e.eval_dm);
    inc.add(e.sens.solved.inclination_deg - inclination_deg + sys.inclination_deg, e.sens, 0,
            cal_cov, e.eval_cov);
    tf.add(toolface_error_deg(e.sens.solved.toolface_deg, t) + sys.toolface_deg, e.sens, 1, cal_cov,
           e.eval_cov);
  }
  out.inclination = inc.result(cal_cov);
  out.toolface = tf.result(cal_cov);
  return out;
}

}  // namespace balcal
