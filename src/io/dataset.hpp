#pragma once
/// \file dataset.hpp
/// Inclination sets and calibration positions found in a TurntableData (docs/csv.md).
/// Positions whose reference inclinations agree within the set tolerance form a set, labelled by
/// their mean inclination. Positions at I = 90° (T = 0°: x-up, T = 90°: y-up) and I = 0° (z-up)
/// are TC's calibration positions, not test sets.

#include <optional>
#include <string>
#include <vector>

#include "io/turntable_csv.hpp"

namespace balcal::app {

struct DatasetOptions {
  double set_tolerance_deg = 0.05;       ///< --set-tolerance
  double position_tolerance_deg = 0.01;  ///< --position-tolerance
  /// Plausibility check 1 (docs/csv.md, "Plausibility checks"): a row averaged with others (one
  /// (I, T) in all files; every z-up row) that lies, in some axis, more than this fraction of
  /// the group's median |reading| from the group's per-axis median draws a warning. Default 1%:
  /// 10 mg for a reading in g, about 400 times the sample sensor's noise. Finite and ≥ 0.
  double max_reading_spread = 0.01;
  /// Plausibility check 2: a position whose |reading| (of its median) differs from the median
  /// |reading| of all rows by more than this fraction draws a warning. Default 10%. Finite, ≥ 0.
  double max_magnitude_deviation = 0.1;
  /// Plausibility check 3: the rows averaged into one position (temperature_c column) whose
  /// temperatures span more than this, °C, draw a warning: the bias and scale factor move with
  /// temperature (docs/simulator.md), so they are not one reading. Default 2 °C. Finite, ≥ 0.
  double max_temperature_spread_c = 2;
  /// Write each warning to stderr as "balcal: warning: ..." (at most 10, then a count); they are
  /// kept in Dataset::warnings either way.
  bool print_warnings = true;
};

/// One inclination set: indices into TurntableData::positions, sorted by toolface.
struct InclinationSet {
  double inclination_deg = 0;  ///< mean reference inclination of its positions
  std::vector<int> positions;
};

/// TC's calibration positions (indices into TurntableData::positions), when present.
struct TcPositions {
  std::optional<int> x_up;  ///< I = 90°, T = 0° (within the position tolerance)
  std::optional<int> y_up;  ///< I = 90°, T = 90°
  std::vector<int> z_up;    ///< every position at I = 0° (its toolface is meaningless); their
                            ///< readings are averaged, weighted by reading_count
};

struct Dataset {
  TurntableData data;
  std::vector<InclinationSet> sets;  ///< sorted by decreasing inclination, as the paper lists them
  TcPositions tc;
  double set_tolerance_deg = 0.05;  ///< the DatasetOptions::set_tolerance_deg it was built with
  /// "FILE:LINE: ..." for every implausible position (DatasetOptions::max_reading_spread,
  /// max_magnitude_deviation and max_temperature_spread_c), in file order. The data is used as it
  /// is.
  std::vector<std::string> warnings;
};

/// Groups positions into sets and finds TC's positions. Positions within the set tolerance of
/// 0° are z-up; those at 90° with T = 0° or 90° are x-up and y-up; every other position belongs
/// to a set (a set may also lie at 90°). Implausible positions (docs/csv.md, "Plausibility
/// checks") are listed in Dataset::warnings (and printed, see DatasetOptions). Throws InputError on
/// a bad option.
[[nodiscard]] Dataset build_dataset(TurntableData data, const DatasetOptions& options);

/// build_dataset() of several files: the plausibility checks run over all of them (rows at the
/// same exact (I, T) in several files must agree too), then positions at the same exact (I, T)
/// are merged (averaged over all their rows) and the source names joined with ", ".
[[nodiscard]] Dataset build_dataset(std::vector<TurntableData> parts,
                                    const DatasetOptions& options);

/// The position of `set` whose toolface is within `tolerance_deg` of `toolface_deg` (compared
/// across 0°/360°), or nullopt. When several match (a sweep holding both 0° and 360°), the
/// nearest; on a tie, the first in the set's toolface order.
[[nodiscard]] std::optional<int> find_in_set(const Dataset& dataset, const InclinationSet& set,
                                             double toolface_deg, double tolerance_deg);

/// z-up's reading for TC: the mean of the readings of every tc.z_up position, weighted by
/// reading_count (so it is the mean of all their rows); nullopt when there is no z-up position.
[[nodiscard]] std::optional<Eigen::Vector3d> mean_z_up_reading(const Dataset& dataset);

}  // namespace balcal::app
