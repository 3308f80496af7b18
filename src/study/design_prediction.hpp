#pragma once
/// \file design_prediction.hpp
/// The analytic side of `balcal design` (docs/design.md): what the error model of
/// include/balcal/error_model.hpp predicts for the simulator's error model, cell by cell of a
/// StudyLayout, to set beside the Monte Carlo engine (monte_carlo.hpp).
///
/// Deterministic part, exact: the noise-free session (every random term 0: true_attitude() with
/// a zero deviation, sensor_output_v() unrounded) is calibrated and evaluated through the core,
/// so bias, scale, misalignment, nonlinearity, base tilt, wobble and the encoder quantisation
/// enter exactly, not linearised. Random part, first order: the design is linearised at those
/// noise-free readings (linearize_design()) and the reading covariances are propagated by
/// balcal::SeriesPredictionAccumulator, as ErrorPredictor::sweep() does (prediction.hpp):
///   per averaged reading  Σ = [(noise_uv·1e-6)² + q²/12·(1 + (n−1)·ρ)]/n · I,   q = 10^−decimals
///   V, ρ = (6/π²)·Σ_{k≥1} exp(−4π²k²σ²/q²)/k²  (correlation of the rounding errors of the n
///   readings of one position: 1 without noise, < 1e-4 once σ > q/2),
/// plus each position's positioning noise and bearing play through K, the affine part of the
/// simulator's accelerometer (accelerometer_model(), position_noise_covariance()).
/// A sweep point that is a calibration position (the per-set protocol) is that calibration
/// reading (ReadingSharing::same_sweep). The sector rule uses the sector of the noise-free
/// reading; at a sector boundary the Monte Carlo result is the one to trust.

#include <string>
#include <vector>

#include "balcal/prediction.hpp"
#include "study/monte_carlo.hpp"

namespace balcal::app {

/// Variance, V², of the rounding error of the mean of n readings rounded to a step q (V), each
/// with white noise σ (V): q²/12·(1 + (n − 1)·ρ)/n, ρ as in the file comment. 0 when q = 0.
[[nodiscard]] double rounding_variance(double step_v, double noise_v, int readings) noexcept;

/// The reading noise of one averaged position (readings_per_position readings): white noise
/// and rounding (calibration and evaluation alike) and the turntable's positioning noise and
/// bearing play.
[[nodiscard]] balcal::ReadingNoise<double> reading_noise(const SensorModel& model,
                                                         int readings_per_position);

/// The prediction of one cell of the layout.
struct CellForecast {
  balcal::SeriesPrediction<double> inclination;  ///< dI
  balcal::SeriesPrediction<double> toolface;     ///< dT
};

/// Geometry of one triplet of a calibration.
struct GroupGeometry {
  double det_w = 0;         ///< |det W_g|, the determinant of the ideal readings in g (g³)
  double relative_det = 0;  ///< |det S_g|/(‖s₁‖‖s₂‖‖s₃‖) of the noise-free readings
  double condition = 0;     ///< 2-norm condition number of S_g
};

/// Geometry of one calibration (a method at one Ic) at the noise-free readings.
struct CalibrationGeometry {
  std::vector<GroupGeometry> groups;  ///< empty for least squares
  double condition = 0;               ///< worst group's condition number, or cond(S) (3×N) for LS
};

/// The analytic prediction of a study: one CellForecast per layout cell, one geometry per
/// layout calibration.
struct StudyPrediction {
  std::vector<CellForecast> cells;
  std::vector<CalibrationGeometry> calibrations;
};

/// Predicts every cell of `layout` (built from `config`). Throws InputError when a calibration
/// fails on the noise-free readings (e.g. a singular design at that Ic), naming method and Ic.
[[nodiscard]] StudyPrediction predict_study(const StudyConfig& config, const StudyLayout& layout);

/// The noise-free averaged readings of the session (every random term 0, no rounding), volts.
[[nodiscard]] std::vector<Eigen::Vector3d> noise_free_session(const SensorModel& model,
                                                              const StudyLayout& layout);

}  // namespace balcal::app
