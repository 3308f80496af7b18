#pragma once
/// \file calibration_export.hpp
/// `balcal calibrate FILE --method M --format text|json|cpp` (docs/output.md): the correction
/// matrices of one method, one entry per inclination set, as readable text, JSON, or a
/// self-contained C++ header for firmware. Every format is deterministic (no date, no host).

#include <cstddef>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "balcal/correction.hpp"
#include "study/evaluate.hpp"

namespace balcal::app {

/// What `balcal calibrate` exports: the corrections of one method.
struct CalibrationExport {
  Method method = Method::EABC;
  std::string source;  ///< input file name(s), written into every format's header
  struct Entry {
    double set_inclination_deg = 0;          ///< the set this correction is for
    double calibration_inclination_deg = 0;  ///< inclination it was calibrated at (TC: 0)
    balcal::Correction<double> correction;
  };
  std::vector<Entry> entries;  ///< in set order (decreasing inclination)
  /// Sets for which the method could not calibrate, with the reason (listed, not exported).
  struct Skipped {
    double set_inclination_deg = 0;
    std::string reason;
  };
  std::vector<Skipped> skipped;
  /// The data's plausibility warnings (Evaluation::warnings), written into every format.
  std::vector<std::string> warnings;
};

/// The index of `method` in evaluation.methods. Throws InputError ("method: method M was not
/// evaluated") when it is not there.
[[nodiscard]] std::size_t evaluated_method_index(const Evaluation& evaluation, Method method);

/// The export of `method` from an evaluation: one entry per set where it is available, the
/// others in `skipped`. Throws InputError when `method` is not among evaluation.methods.
[[nodiscard]] CalibrationExport make_calibration_export(const Evaluation& evaluation,
                                                        Method method);

/// Output format of an export: write_calibration_text(), write_calibration_json(),
/// write_calibration_cpp().
enum class CalibrationFormat { text, json, cpp };

/// Human-readable: per set the combined matrix and each group matrix, with condition numbers
/// and relative determinants, 12 significant digits (use json or cpp for full precision).
void write_calibration_text(std::ostream& out, const CalibrationExport& calibration);

/// JSON, 2-space indent, stable key order, full precision (shortest round-trip):
/// {"method", "rule", "source", "entries": [{"set_inclination_deg", "correction": {...}}],
///  "skipped": [{"set_inclination_deg", "reason"}]}; the correction object as in the stats
/// report (write_correction_json).
void write_calibration_json(std::ostream& out, const CalibrationExport& calibration);

/// A self-contained C++17 header: `#pragma once`, `#include <array>`, namespace `ns` holding the
/// method and rule names, and per entry a namespace `set<i>` with `inline constexpr` set and
/// calibration inclinations, the combined matrix (std::array<std::array<double, 3>, 3>,
/// row-major: matrix[row][column]), its condition number, the group condition numbers and
/// relative determinants, and in sector mode the group matrices with the sector origin and
/// width; then `set_inclinations_deg` and `matrices` arrays over the sets. Literals are printed
/// with {:.17g} (they read back to the same doubles). Throws std::invalid_argument when `ns` is
/// not a C++ identifier (optionally qualified with ::).
void write_calibration_cpp(std::ostream& out, const CalibrationExport& calibration,
                           std::string_view ns = "balcal_generated");

/// One `// Warning: TEXT` line per warning (ASCII only, no line continuation): the plausibility
/// warnings in a C or C++ header (cpp here, and the firmware headers of firmware_export.hpp).
void write_warning_comments(std::ostream& out, const std::vector<std::string>& warnings);

/// Dispatches on `format` (cpp with the default namespace).
void write_calibration(std::ostream& out, const CalibrationExport& calibration,
                       CalibrationFormat format);

}  // namespace balcal::app
