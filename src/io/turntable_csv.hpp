#pragma once
/// \file turntable_csv.hpp
/// Reader for turntable CSV files (docs/csv.md): a header row naming at least the columns
/// inclination_deg, toolface_deg, ax, ay, az (any order, extra columns ignored; an optional
/// temperature_c column is read and checked); '#' comment
/// lines; blank lines skipped; CRLF accepted. Rows at the same (inclination_deg, toolface_deg),
/// compared as exact numbers, are averaged into one position. Streaming: memory grows with the
/// number of positions, not rows.

#include <array>
#include <cmath>
#include <iosfwd>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace balcal::app {

/// One turntable position with its averaged reading.
struct TurntablePosition {
  double inclination_deg = 0;  ///< reference inclination from the file, degrees
  double toolface_deg = 0;     ///< reference toolface from the file, degrees
  Eigen::Vector3d mean_reading = Eigen::Vector3d::Zero();  ///< mean of (ax, ay, az), file's unit
  int reading_count = 0;                                   ///< rows averaged
  long first_line = 0;  ///< 1-based line of the first row at this position
  /// Per axis (ax, ay, az): the smallest and largest reading of the rows averaged, and the line
  /// of the first row holding each. build_dataset compares them with the median of the kept
  /// readings (rows that disagree far beyond noise: a mislabelled position, docs/csv.md).
  Eigen::Vector3d min_reading = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_reading = Eigen::Vector3d::Zero();
  std::array<long, 3> min_line{};
  std::array<long, 3> max_line{};
  /// The first readings of the position (up to kept_reading_limit, in file order; reading r's
  /// axis k at [3r + k]): the sample whose median is the robust centre of build_dataset's
  /// plausibility checks (docs/csv.md). A position made by hand may leave kept_reading_count at
  /// 0: it is not checked.
  static constexpr int kept_reading_limit = 5;
  std::array<double, 3 * kept_reading_limit> kept_readings{};
  int kept_reading_count = 0;
  /// The temperature_c column (docs/csv.md): rows with a temperature, their mean, and the
  /// coldest and hottest with the line of the first row holding each, °C. temperature_count is
  /// 0 (and the mean NaN) in a file without the column.
  int temperature_count = 0;
  double temperature_sum_c = 0;
  double mean_temperature_c = std::numeric_limits<double>::quiet_NaN();
  double min_temperature_c = std::numeric_limits<double>::quiet_NaN();
  double max_temperature_c = std::numeric_limits<double>::quiet_NaN();
  long min_temperature_line = 0;
  long max_temperature_line = 0;
  /// Adds a row's temperature (NaN: the file has no temperature column, nothing is added).
  void add_temperature(double t_c, long line) noexcept {
    if (std::isnan(t_c)) return;
    if (temperature_count == 0 || t_c < min_temperature_c) {
      min_temperature_c = t_c;
      min_temperature_line = line;
    }
    if (temperature_count == 0 || t_c > max_temperature_c) {
      max_temperature_c = t_c;
      max_temperature_line = line;
    }
    ++temperature_count;
    temperature_sum_c += t_c;
  }
  /// Appends `reading` to kept_readings while fewer than kept_reading_limit are kept.
  void keep_reading(const Eigen::Vector3d& reading) noexcept {
    if (kept_reading_count >= kept_reading_limit) return;
    const auto at = static_cast<std::size_t>(3 * kept_reading_count++);
    for (int k = 0; k < 3; ++k) kept_readings[at + static_cast<std::size_t>(k)] = reading[k];
  }
};

/// A whole file.
struct TurntableData {
  std::string source;                        ///< file name as given (for messages)
  std::vector<TurntablePosition> positions;  ///< in order of first appearance
  std::vector<std::string> comments;         ///< text of the '#' lines, without the leading '#'
  long row_count = 0;                        ///< data rows read
  bool has_temperature = false;              ///< the header has a temperature_c column
};

/// Reads a turntable CSV from a stream. `source` names it in messages.
/// Throws InputError (file, line, column) on: no header, a missing required column, a duplicated
/// required column, a row with too few or too many fields, a non-numeric or non-finite field,
/// and a file without data rows.
/// With `split_temperature_c` (°C, ≥ 0) a row at an (I, T) already read joins the first position
/// there whose rows so far average within that many °C of its temperature_c, else it starts a
/// new position at the same (I, T): the soaked sessions of a file over temperature stay apart
/// (`balcal calibrate`, docs/calibration-file.md). Without it, or in a file without the column,
/// every row at one (I, T) is averaged into one position.
[[nodiscard]] TurntableData read_turntable_csv(
    std::istream& in, const std::string& source,
    std::optional<double> split_temperature_c = std::nullopt);

/// Opens and reads `path`; throws InputError when it cannot be opened.
[[nodiscard]] TurntableData read_turntable_csv_file(
    const std::string& path, std::optional<double> split_temperature_c = std::nullopt);

}  // namespace balcal::app
