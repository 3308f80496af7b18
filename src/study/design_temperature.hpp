#pragma once
/// \file design_temperature.hpp
/// The temperature part of `balcal design` (docs/temperature.md): what a tool loses without
/// temperature compensation and how many calibration temperatures it needs. For every cell of a
/// study (protocol, method, inclination), σ_T and dT p-p, degrees, over a temperature range for
///  - a tool calibrated at one temperature and used across the range, and
///  - a temperature table (include/balcal/temperature_table.hpp) of n equally spaced calibration
///    temperatures over the range, interpolated linearly in temperature or fitted by a
///    least-squares polynomial,
/// each evaluated at every `step_c` of the range and at every table's grid points and midpoints.
///
/// The thermal error is computed exactly, not to first order: each calibration is balcal::
/// calibrate() of the noise-free session of the sensor at its grid temperature
/// (model_at_temperature(), as design_prediction.hpp's deterministic part), and every sweep point
/// is solved through the table, balcal::solve(table, M, t), from the noise-free reading of the
/// sensor at t: the firmware's path, exact at every grid temperature. (A first-order figure, the
/// temperature change as a change ΔM of the evaluation readings through ∂T/∂M, is within 0.9 %
/// of σ_T for the uncompensated default model over 25–150 °C, docs/temperature.md; the error
/// model has no linearisation of an interpolated table.) The random part is the cell's isothermal
/// prediction (noise_std_dev_deg): σ_T(t) = sqrt(σ_T,sys(t)² + σ_T,noise²).

#include <optional>
#include <vector>

#include "study/design_prediction.hpp"
#include "study/monte_carlo.hpp"

namespace balcal::app {

/// Most calibration temperatures of one table.
inline constexpr int max_temperature_grid_count = 12;
/// Most evaluation temperatures of one study.
inline constexpr std::size_t max_temperature_samples = 2000;

/// What the temperature study evaluates.
struct TemperatureStudyConfig {
  double low_c = 25;  ///< the range, °C: low < high, both in the simulator's −60…300 °C
  double high_c = 150;
  /// The single calibration temperature of the uncompensated tool, °C; nullopt: the model's
  /// reference_temperature_c (25 °C by default), where the isothermal prediction is made.
  std::optional<double> single_c;
  /// Calibration temperature counts of the tables, each 2…max_temperature_grid_count, ascending.
  std::vector<int> grid_counts{2, 3, 4, 5, 6};
  double step_c = 2.5;      ///< evaluation step over the range, °C, > 0
  double tolerance = 0.10;  ///< "within tolerance": worst σ_T ≤ (1 + tolerance)·isothermal σ_T
  /// The tables' fit in temperature: 0 piecewise linear; D (1 to 3) the least-squares
  /// polynomial of degree D, of degree n − 1 (through every point) for a table of n ≤ D.
  int polynomial_degree = 0;
};

/// Throws InputError (naming the option) when `config` cannot run.
void validate_temperature_study(const TemperatureStudyConfig& config);

/// The n equally spaced calibration temperatures low + k·(high − low)/(n − 1), °C, k = 0…n−1.
[[nodiscard]] std::vector<double> temperature_grid(double low_c, double high_c, int n);

/// One cell's figures at one evaluation temperature, degrees.
struct TemperaturePoint {
  double sigma_T_systematic_deg = 0;  ///< σ over the sweep of the noise-free dT (N − 1), exact
  double sigma_T_deg = 0;             ///< sqrt(systematic² + the isothermal noise part²)
  double dT_pp_deg = 0;               ///< p-p over the sweep of the noise-free dT
  double dT_aver_deg = 0;             ///< mean of the noise-free dT
};

/// One calibration over temperature (the single temperature, or a table of n) of one cell.
struct TemperatureCurve {
  int grid_count = 1;                    ///< 1: calibrated at the single temperature only
  std::vector<double> grid_c;            ///< the calibration temperatures, °C
  std::vector<TemperaturePoint> points;  ///< at TemperatureStudy::temperatures_c
  std::size_t worst = 0;                 ///< index of the largest σ_T
  std::size_t worst_pp = 0;              ///< index of the largest dT p-p
  /// Index of the largest σ_T among the grid's interval midpoints; nullopt for one temperature.
  std::optional<std::size_t> worst_midpoint;
};

/// One study cell (protocol, method, inclination) over temperature.
struct TemperatureCell {
  double noise_sigma_T_deg = 0;  ///< the cell's isothermal random part, used at every temperature
  /// The isothermal tool: calibrated at each evaluation temperature and used there (grid_count
  /// 0, grid_c empty) — what a table tends to as its spacing shrinks. At the model's reference
  /// temperature it is the cell's prediction (design_prediction.hpp).
  TemperatureCurve isothermal;
  std::vector<TemperatureCurve> curves;  ///< [0]: the single temperature; then grid_counts order
  /// The fewest calibration temperatures whose σ_T is within the tolerance of the isothermal
  /// σ_T at every evaluation temperature (1: the single one suffices); nullopt: no table is.
  std::optional<int> temperatures_needed;
};

/// Whether `curve` is within `tolerance` of `isothermal` at every evaluation temperature:
/// σ_T ≤ (1 + tolerance)·σ_T,iso + 1e-9°.
[[nodiscard]] bool within_tolerance(const TemperatureCurve& curve,
                                    const TemperatureCurve& isothermal, double tolerance);

/// The temperature study of a design study.
struct TemperatureStudy {
  TemperatureStudyConfig config;
  double single_c = 25;                ///< the single calibration temperature used, °C
  std::vector<double> temperatures_c;  ///< evaluation temperatures, ascending
  std::vector<TemperatureCell> cells;  ///< StudyLayout::cells order
};

/// Runs the temperature study of `config`'s cells (layout built from config, prediction from
/// predict_study()). Throws InputError when a calibration fails on the noise-free readings at a
/// grid temperature, naming method, Ic and temperature.
[[nodiscard]] TemperatureStudy predict_temperature_study(const StudyConfig& config,
                                                         const StudyLayout& layout,
                                                         const StudyPrediction& prediction,
                                                         const TemperatureStudyConfig& temperature);

}  // namespace balcal::app
