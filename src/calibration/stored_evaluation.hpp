#pragma once
/// \file stored_evaluation.hpp
/// `balcal stats SESSION.csv --cal tool.json`: a stored calibration evaluated on another turntable
/// session (held out: none of its readings calibrated anything), beside the file's in-sample
/// figures (docs/calibration-file.md). A calibration with a temperature grid corrects each
/// position at its temperature through the table over temperature × inclination; a session of
/// several soak temperatures is reported per temperature.

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "balcal/stats.hpp"
#include "calibration/calibration_file.hpp"
#include "io/dataset.hpp"
#include "report/report.hpp"

namespace balcal::app {

/// How the stored sets correct a reading.
enum class StoredUse {
  /// balcal::solve(table, M): matrices interpolated at the reading's inclination; with a
  /// temperature grid balcal::solve(TemperatureTable, M, t), also at the reading's temperature
  interpolate,
  nearest,  ///< the set whose calibration inclination is nearest the table's solved I
  single,   ///< one set for every reading (--cal-inclination X: the set nearest X)
};

struct StoredSetResult {
  /// The session temperature this set belongs to (StoredEvaluation::temperatures), °C; nullopt:
  /// the report has no temperature.
  std::optional<double> temperature_c;
  double set_inclination_deg = 0;
  balcal::ErrorStats<double> held_out;
  /// The file's in-sample errors of the stored set at this set's inclination (within the set
  /// tolerance), when it has one.
  std::optional<balcal::ErrorStats<double>> in_sample;
  int max_passes = 0;       ///< interpolate: most passes a reading took
  double mean_passes = 0;   ///< interpolate: mean passes
  std::size_t clamped = 0;  ///< readings solved outside the table's inclinations
  /// Through a temperature grid: readings colder than its coldest or hotter than its hottest
  /// temperature (corrected with that end temperature's matrices, balcal::TemperatureRange).
  std::size_t temperature_below = 0;
  std::size_t temperature_above = 0;
};

/// A soak temperature of a session, °C: the temperature its sets are headed with (its rows'
/// mean, to 0.1 °C, or --temperature) and its rows' range.
struct SessionTemperature {
  double temperature_c = 0;
  double min_temperature_c = 0;
  double max_temperature_c = 0;
};

/// One soak temperature of a session: its positions as a data set.
struct StoredSession {
  Dataset dataset;
  /// nullopt: the report has no temperature (a session of one temperature or none, evaluated
  /// with a file without a grid).
  std::optional<SessionTemperature> temperature;
};

struct StoredEvaluation {
  std::string session;      ///< the session file(s)
  std::string calibration;  ///< the calibration file
  const CalibrationFile* file = nullptr;
  StoredUse use = StoredUse::interpolate;
  double single_inclination_deg = 0;  ///< single: the calibration inclination of the set used
  /// The session's temperatures, in its order; empty: the report has no temperature.
  std::vector<SessionTemperature> temperatures;
  std::vector<StoredSetResult> sets;  ///< the session's sets, in its order (by temperature)
};

/// Corrects every position of every set of every part of `session` with the stored calibration.
/// `single_deg`: StoredUse::single with the set nearest it. With a temperature grid each position
/// is solved at its rows' mean temperature_c, or at `temperature_c` (°C, --temperature) when the
/// session has no such column, and the in-sample figures are the file's set at that
/// temperature (within the file's temperature tolerance) and inclination. Throws InputError when
/// the session has no set; with a grid when it has neither a temperature_c column nor
/// `temperature_c`, has both, or `use` is not interpolate; without a grid when `temperature_c`
/// is given.
[[nodiscard]] StoredEvaluation evaluate_stored(const std::vector<StoredSession>& session,
                                               const CalibrationFile& file, const std::string& path,
                                               StoredUse use, std::optional<double> single_deg,
                                               double set_tolerance_deg,
                                               std::optional<double> temperature_c);

/// The held-out figures of a report per session temperature as evaluations of the file's method
/// (each set's held-out errors as its result, without points or correction), one per
/// temperature, for render_sigma_t_temperature_plot() (plot_svg.hpp). Precondition:
/// !evaluation.temperatures.empty(). Throws InputError when the file's method is unknown.
[[nodiscard]] std::vector<TemperatureEvaluation> held_out_by_temperature(
    const StoredEvaluation& evaluation);

/// The table: per session set, held-out mean/p-p/σ of dI and dT and the in-sample σ_I and σ_T,
/// degrees; text and md as a Markdown table (one per session temperature, headed by it, with
/// the readings clamped to the grid's end temperatures), csv with one row per set (with
/// temperatures: a temperature_c field first, temperature_below and temperature_above last).
/// json is refused.
void write_stored_report(std::ostream& out, const StoredEvaluation& evaluation,
                         ReportFormat format);

}  // namespace balcal::app
