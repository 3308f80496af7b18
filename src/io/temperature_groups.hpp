#pragma once
/// \file temperature_groups.hpp
/// The soak temperatures of turntable files with a temperature_c column (docs/calibration-file.md,
/// "Calibration over temperature"): the positions, read apart by temperature
/// (read_turntable_csv's split_temperature_c), grouped by their mean temperatures.

#include <string>
#include <vector>

#include "io/turntable_csv.hpp"

namespace balcal::app {

/// The positions of one calibration temperature.
struct TemperatureGroup {
  /// The grid temperature, °C: the mean temperature of the group's rows, rounded to 0.1 °C.
  double temperature_c = 0;
  double min_temperature_c = 0;  ///< the coldest row of the group, °C
  double max_temperature_c = 0;  ///< the hottest row of the group, °C
  /// Per input file holding positions of this group, those positions (source, comments and
  /// has_temperature as the file's; row_count the rows of these positions).
  std::vector<TurntableData> parts;
};

/// Groups the positions of `files` by temperature: their mean temperatures sorted, a gap of more
/// than `tolerance_c` (°C, ≥ 0) between neighbours starts a new group; groups in increasing
/// temperature. Files without a temperature_c column give no group (an empty result when none
/// has it). Throws InputError naming the file when some files have the column and others not.
[[nodiscard]] std::vector<TemperatureGroup> group_by_temperature(
    const std::vector<TurntableData>& files, double tolerance_c);

/// "25 °C (rows 24.9 to 25.1 °C)": one group's temperature and its rows' range for people.
[[nodiscard]] std::string describe_temperature(double temperature_c, double min_temperature_c,
                                               double max_temperature_c);

/// "25 °C (rows 24.9 to 25.1 °C), 150 °C (rows ...)": the grid for people.
[[nodiscard]] std::string describe_temperature_grid(const std::vector<TemperatureGroup>& groups);

}  // namespace balcal::app
