#pragma once
/// \file stored_evaluation.hpp
/// `balcal stats SESSION.csv --cal tool.json`: a stored calibration evaluated on another turntable
/// session (held out: none of its readings calibrated anything), beside the file's in-sample
/// figures (docs/calibration-file.md).

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "balcal/stats.hpp"
#include "calibration_file.hpp"
#include "dataset.hpp"
#include "report.hpp"

namespace balcal::app {

/// How the stored sets correct a reading.
enum class StoredUse {
  interpolate,  ///< balcal::solve(table, M): matrices interpolated at the reading's inclination
  nearest,      ///< the set whose calibration inclination is nearest the table's solved I
  single,       ///< one set for every reading (--cal-inclination X: the set nearest X)
};

struct StoredSetResult {
  double set_inclination_deg = 0;
  balcal::ErrorStats<double> held_out;
  /// The file's in-sample errors of the stored set at this set's inclination (within the set
  /// tolerance), when it has one.
  std::optional<balcal::ErrorStats<double>> in_sample;
  int max_passes = 0;       ///< interpolate: most passes a reading took
  double mean_passes = 0;   ///< interpolate: mean passes
  std::size_t clamped = 0;  ///< readings solved outside the table's inclinations
};

struct StoredEvaluation {
  std::string session;      ///< the session file(s)
  std::string calibration;  ///< the calibration file
  const CalibrationFile* file = nullptr;
  StoredUse use = StoredUse::interpolate;
  double single_inclination_deg = 0;  ///< single: the calibration inclination of the set used
  std::vector<StoredSetResult> sets;  ///< the session's sets, in its order
};

/// Corrects every position of every set of `session` with the stored calibration. `single_deg`:
/// StoredUse::single with the set nearest it. Throws InputError when the session has no set.
[[nodiscard]] StoredEvaluation evaluate_stored(const Dataset& session, const CalibrationFile& file,
                                               const std::string& path, StoredUse use,
                                               std::optional<double> single_deg,
                                               double set_tolerance_deg);

/// The table: per session set, held-out mean/p-p/σ of dI and dT and the in-sample σ_I and σ_T,
/// degrees; text and md as a Markdown table, csv with one row per set. json is refused.
void write_stored_report(std::ostream& out, const StoredEvaluation& evaluation,
                         ReportFormat format);

}  // namespace balcal::app
