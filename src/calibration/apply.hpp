#pragma once
/// \file apply.hpp
/// `balcal apply` (docs/apply.md): replays a survey log of raw readings (columns ax, ay, az in
/// the calibration's unit) through a Correction and writes inclination, toolface (degrees) and
/// the solve status per row. The log is read in chunks of whole lines cut into pieces that threads
/// parse, solve and format independently (csv_pieces.hpp); the output is written in file order,
/// so memory is bounded by the chunk size, not by the file, and the bytes do not depend on the
/// thread count.

#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "balcal/correction.hpp"
#include "calibration/calibration_file.hpp"
#include "isa/batch_solver.hpp"

namespace balcal::app {

/// Scalar type of the correction and the solve.
enum class ApplyScalar { f64, f32 };

struct ApplyOptions {
  std::vector<std::string> keep;  ///< log columns copied to the output, in this order
  ApplyScalar scalar = ApplyScalar::f64;
  unsigned threads = 0;  ///< threads parsing, solving and formatting; 0: the hardware's concurrency
  /// The batch solver's instruction set; nullptr: the widest this CPU runs. The output's last
  /// digits may depend on it (never on `threads`).
  const BatchSolver* solver = nullptr;
  std::size_t block_rows = 4096;  ///< rows a thread solves and formats at a time (0 counts as 1)
  /// --temperature: the sensor temperature of every row, °C, for a log without a temperature_c
  /// column solved through a temperature table (refused with the column or without a table).
  std::optional<double> temperature_c;
};

/// Reads the whole log without solving (the first pass before writing to a stream that cannot be
/// taken back). Returns the number of data rows. Throws InputError (file, line, column) on any
/// problem apply_log() would report.
std::size_t validate_log(std::istream& in, const std::string& source, const ApplyOptions& options);

/// Rows solved through a table whose interpolation point lay outside it (the end set's matrices
/// were used) or whose passes did not converge (balcal::TableAttitude).
struct TableRowCounts {
  std::size_t below = 0;
  std::size_t above = 0;
  std::size_t not_converged = 0;
  /// Through a temperature table: rows colder than its coldest or hotter than its hottest
  /// temperature (corrected with the end temperature's matrices: balcal::TemperatureRange).
  std::size_t temperature_below = 0;
  std::size_t temperature_above = 0;
};

/// Reads the log, solves every row through `correction` with options.solver (in parallel) and
/// writes the output CSV (header `KEEP...,inclination_deg,toolface_deg,status`) to `out`. Returns
/// the number of data rows. Throws InputError on bad input, possibly after writing some blocks:
/// the caller must discard `out` then. Output does not depend on options.threads.
/// With a `table` (a calibration file of several sets) each row is solved by
/// balcal::solve(*table, M) instead (in the same parallel pieces; `correction` and the batch
/// solver are then unused), and `counts` receives the rows outside the table.
/// With a `temperature_table` (a calibration file with a temperature grid; `table` unused) each
/// row is solved by balcal::solve(*temperature_table, M, t), t the row's temperature_c or
/// options.temperature_c; InputError naming the log when it has neither, or both.
std::size_t apply_log(std::istream& in, const std::string& source,
                      const balcal::Correction<double>& correction, const ApplyOptions& options,
                      std::ostream& out, const AppCorrectionTable* table = nullptr,
                      TableRowCounts* counts = nullptr,
                      const AppTemperatureTable* temperature_table = nullptr);

/// The float version of `c`: the same rule, group structure and sector origin, each matrix
/// rounded to float (recalibrated in float from exactly identity W and S = C⁻¹, so the result is
/// C within a few float roundings times cond(C)). Throws InputError when float cannot hold it.
[[nodiscard]] balcal::Correction<float> to_float_correction(const balcal::Correction<double>& c);

/// The output name of a status: the AttitudeStatus enumerator ("ok", "toolface_undefined",
/// "zero_vector", "non_finite_input").
[[nodiscard]] const char* status_name(balcal::AttitudeStatus s) noexcept;

}  // namespace balcal::app
