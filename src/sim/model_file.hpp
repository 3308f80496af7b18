#pragma once
/// \file model_file.hpp
/// The simulator's model files (docs/simulator.md): every parameter of a SimulationConfig as a
/// "key = value" line, the checks of a whole configuration, and the parser of a model file and
/// of a simulated CSV's comment header.

#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "sim/simulate.hpp"

namespace balcal::app {

// --- Model files ------------------------------------------------------------------------------

/// One parameter of a model file: its key, unit and meaning (for --help and docs).
struct ParameterInfo {
  std::string key;    ///< e.g. "bias_x_mg"
  std::string unit;   ///< e.g. "mg"; empty for counts and flags
  std::string help;   ///< one line
  std::string group;  ///< "Run", "Accelerometer", "Turntable", "Plan" or "Temperature"
};

/// Every key a model file (and a simulated file's header) may hold, in the order they are written.
[[nodiscard]] const std::vector<ParameterInfo>& model_parameters();

/// The value of `key` in `config` as model-file text (doubles in shortest round-trip form).
/// Precondition: key is one of model_parameters().
[[nodiscard]] std::string parameter_value(const SimulationConfig& config, std::string_view key);

/// Sets `key` from `text`; returns "" when done, else why not ("unknown key", "'abc' is not a
/// finite number", "... out of range [min, max]"), leaving `config` unchanged.
[[nodiscard]] std::string try_set_parameter(SimulationConfig& config, std::string_view key,
                                            std::string_view text);

/// Sets `key` from `text`. Throws InputError(source, line, key, message) for an unknown key or a
/// bad value (not a number, out of range).
void set_parameter(SimulationConfig& config, std::string_view key, std::string_view text,
                   const std::string& source, long line);

/// Checks the whole configuration (ranges that involve several keys, plan size). Throws
/// InputError(source, 0, key, message) naming the offending key.
void validate(const SimulationConfig& config, const std::string& source);

/// The model file text of `config`: one "key = value" line per parameter, each line prefixed
/// with `prefix` ("# " in a CSV header).
[[nodiscard]] std::string format_model(const SimulationConfig& config,
                                       std::string_view prefix = "");

/// Parses a model file: "key = value" lines; '#' starts a comment line; blank lines skipped;
/// CRLF accepted. Keys not in the file keep their values from `base`. A key given twice is an
/// error. Throws InputError naming source, line and key; validates the result.
[[nodiscard]] SimulationConfig read_model_text(std::istream& in, const std::string& source,
                                               const SimulationConfig& base = {});

/// Opens and parses a model file; throws InputError when it cannot be opened.
[[nodiscard]] SimulationConfig read_model_file(const std::string& path,
                                               const SimulationConfig& base = {});

/// The configuration recorded in a simulated CSV's comment header: the "# key = value" lines
/// before the header row, parsed as a model file (other comment lines are ignored). Throws
/// InputError (with the CSV's line numbers) when a header line is bad or a key is missing.
[[nodiscard]] SimulationConfig read_model_from_csv_header(std::istream& csv,
                                                          const std::string& source);

}  // namespace balcal::app
