#pragma once
/// \file calibration_file.hpp
/// The calibration file (docs/calibration-file.md): `balcal calibrate … -o tool.json` writes it,
/// `balcal apply LOG --cal tool.json` and `balcal stats SESSION.csv --cal tool.json` read it.
/// A versioned JSON document with the unit of the raw readings, the provenance (balcal version,
/// serial, UTC time, source files with SHA-256) and per calibration set every matrix, the sector
/// geometry, the condition numbers and the set's in-sample error figures. Matrices are written
/// with the shortest digits that read back to the same doubles.

#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "balcal/correction.hpp"
#include "balcal/correction_table.hpp"
#include "balcal/stats.hpp"
#include "balcal/temperature_table.hpp"
#include "study/evaluate.hpp"

namespace balcal::app {

/// The "format" field of every calibration file.
inline constexpr std::string_view calibration_file_format = "balcal-calibration";
/// The newest format version this balcal reads, and the one it writes for a calibration over
/// temperature fitted by a polynomial in temperature (temperature_polynomial_degree).
inline constexpr int calibration_file_version = 3;
/// The version written for a calibration over temperature interpolated piecewise-linearly (a
/// temperature grid: temperature_grid_c, each set's temperature_c).
inline constexpr int calibration_file_version_with_temperature = 2;
/// The version written for a file without a temperature grid: version 1, byte for byte the file
/// of earlier balcal versions, which read it.
inline constexpr int calibration_file_version_without_temperature = 1;
/// The unit of the raw readings when --unit is not given: volts, the unit of the bundled sample
/// and of `balcal simulate` (5 V/g).
inline constexpr std::string_view default_reading_unit = "V";
/// Most calibration sets a file may hold (the app's CorrectionTable size).
inline constexpr int max_calibration_sets = 64;

/// Most calibration temperatures a file may hold (the app's TemperatureTable size).
inline constexpr int max_calibration_temperatures = 16;
/// `balcal calibrate` groups the positions of a turntable file with a temperature_c column by
/// temperature: positions whose mean temperatures lie more than this apart (after sorting) are in
/// different groups, and rows at one (I, T) more than this from a position's mean start another
/// position (read_turntable_csv). °C; --temperature-tolerance.
inline constexpr double default_temperature_tolerance_c = 5;

using AppCorrectionTable = balcal::CorrectionTable<double, max_calibration_sets>;
using AppTemperatureTable =
    balcal::TemperatureTable<double, max_calibration_temperatures, max_calibration_sets>;

/// One calibration set of a file.
struct CalibrationFileSet {
  double set_inclination_deg = 0;          ///< the turntable set this correction was made for
  double calibration_inclination_deg = 0;  ///< inclination of its calibration positions (TC: 0)
  balcal::Correction<double> correction;
  /// The set's errors with its own correction (the paper's protocol), when computed.
  std::optional<balcal::ErrorStats<double>> in_sample;
  /// The grid temperature this set was calibrated at, °C (a file with a temperature grid only).
  std::optional<double> temperature_c = std::nullopt;
};

struct CalibrationFileSource {
  std::string file;
  std::string sha256;  ///< 64 lowercase hex digits
};

/// The whole file.
struct CalibrationFile {
  int format_version = calibration_file_version_without_temperature;
  std::string balcal_version;
  std::string method;  ///< as balcal names it ("EABC", "EABC-blend", ...)
  std::string rule;    ///< balcal::to_string(CombineRule)
  std::string unit = std::string(default_reading_unit);
  std::string serial;
  std::string created_utc;  ///< ISO 8601, "2026-01-31T12:00:00Z"
  std::vector<CalibrationFileSource> sources;
  /// The calibration temperatures, °C, increasing; empty: no temperature axis (version 1).
  std::vector<double> temperature_grid_c;
  /// The grouping tolerance the grid was found with, °C (with a grid only).
  double temperature_tolerance_c = 0;
  /// With a grid: the degree of the least-squares polynomial in temperature the sets are
  /// combined by (balcal::TemperatureTable::use_polynomial, version 3); 0: piecewise linear.
  int temperature_polynomial_degree = 0;
  /// In the order written: by increasing temperature (with a grid), then decreasing set
  /// inclination.
  std::vector<CalibrationFileSet> sets;
};

/// What `balcal calibrate` knows beyond the evaluation.
struct CalibrationFileInfo {
  std::string unit = std::string(default_reading_unit);
  std::string serial;
  std::string created_utc;           ///< empty: now
  std::vector<std::string> sources;  ///< files hashed into the provenance
};

/// The file of `method` from an evaluation (each set's correction and its in-sample errors).
/// Throws InputError when the method calibrated no set, std::runtime_error when a source cannot
/// be read for its hash.
[[nodiscard]] CalibrationFile make_calibration_file(const Evaluation& evaluation, Method method,
                                                    const CalibrationFileInfo& info);

/// The file of `method` over temperature (version 2): the sets of every group's evaluation,
/// each with its group's temperature, and the grid. Precondition: at least two groups, in
/// increasing temperature. Throws InputError when the method calibrated no set at some
/// temperature, or the grid does not fit the app's table (max_calibration_temperatures).
/// set_temperature_polynomial() then chooses a polynomial fit (version 3).
[[nodiscard]] CalibrationFile make_calibration_file(
    const std::vector<TemperatureEvaluation>& by_temperature, Method method,
    const CalibrationFileInfo& info, double tolerance_c);

/// Combines the file's grid temperatures by the least-squares polynomial of `degree` (1 to
/// balcal::max_temperature_polynomial_degree; the file becomes version 3), or piecewise-linearly
/// with 0 (version 2). Throws InputError (field `field`) when the file has no grid, the degree is
/// out of range or not below the number of grid temperatures.
void set_temperature_polynomial(CalibrationFile& file, int degree, const std::string& field);

/// The file of one correction without error figures: TC from a file of x-up, y-up and z-up
/// alone (no inclination set to evaluate), listed at I = 0°, TC's calibration inclination.
[[nodiscard]] CalibrationFile make_calibration_file(const balcal::Correction<double>& correction,
                                                    Method method, const CalibrationFileInfo& info);

/// The current UTC time, "YYYY-MM-DDTHH:MM:SSZ".
[[nodiscard]] std::string utc_now_iso8601();

/// Writes `file` as JSON (2-space indent, stable key order, shortest round-trip numbers).
void write_calibration_file(std::ostream& out, const CalibrationFile& file);

/// Parses a calibration file. Throws InputError (`source`, line, field, message) when it is not
/// JSON, not a balcal calibration file, of a newer or unknown format version, misses a field, or
/// holds a matrix that fails calibrate()'s checks (balcal::correction_from_matrices()).
[[nodiscard]] CalibrationFile parse_calibration_file(std::string_view text,
                                                     const std::string& source);

/// Reads and parses the file at `path` (InputError when it cannot be opened).
[[nodiscard]] CalibrationFile read_calibration_file(const std::string& path);

/// True when the file at `path` starts (after white space and a UTF-8 BOM) with '{': a calibration
/// file rather than a turntable CSV.
[[nodiscard]] bool looks_like_calibration_file(const std::string& path);

/// Throws InputError naming both units when the user's declared unit of the readings differs
/// from the file's (exact, case-sensitive: "mV" is not "MV").
void require_unit(const CalibrationFile& file, const std::string& path,
                  const std::string& declared_unit);

/// The table of the file's distinct calibration inclinations (sets calibrated at the same
/// inclination must hold the same matrices, e.g. --cal-inclination X: one entry). Throws
/// InputError when they differ or the table cannot hold them, and for a file with a temperature
/// grid (make_temperature_table() reads that).
[[nodiscard]] std::unique_ptr<AppCorrectionTable> make_correction_table(const CalibrationFile& file,
                                                                        const std::string& path);

/// The table over temperature × inclination of a file with a temperature grid (sets at the same
/// temperature and inclination must hold the same matrices: one entry), with the file's
/// polynomial fit in temperature if it has one. Throws InputError as make_correction_table()
/// does, and when the file has no temperature grid.
[[nodiscard]] std::unique_ptr<AppTemperatureTable> make_temperature_table(
    const CalibrationFile& file, const std::string& path);

/// The set whose calibration inclination is nearest `inclination_deg` (the first on a tie).
/// Precondition: !file.sets.empty().
[[nodiscard]] const CalibrationFileSet& nearest_set(const CalibrationFile& file,
                                                    double inclination_deg);

}  // namespace balcal::app
