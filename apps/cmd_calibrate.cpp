// `balcal calibrate`: the correction matrices of one method, for people and for firmware.

#include <iostream>
#include <sstream>

#include "calibration_export.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "input_error.hpp"
#include "output_file.hpp"

namespace balcal::cli {

namespace {

struct CalibrateOptions {
  DataOptions data;
  std::string method = "EABC";
  std::string format = "text";
};

void run_calibrate(const CalibrateOptions& o) {
  const auto format = app::parse_calibration_format(o.format);
  if (!format) {
    throw app::InputError("--format", 0, "", "unknown format '" + o.format + "' (text, json, cpp)");
  }
  const app::Method method = parse_one_method(o.method);
  const app::CalibrationExport calibration = calibrate_method(o.data, method);
  std::ostringstream text;
  app::write_calibration(text, calibration, *format);
  app::standard_output() << text.str();
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Correction matrices of one method with their condition numbers: per inclination set "
      "(--cal-inclination per-set) or one for all sets (--cal-inclination X). --format cpp writes "
      "a C++ header with constexpr arrays for a firmware build.\n"
      "Example: balcal calibrate data/sample_turntable.csv --method EABC --cal-inclination 1.2 "
      "--format cpp");
  cmd->add_option("files", options->data.files,
                  "Turntable CSV files (docs/csv.md); several files are merged. Default: the "
                  "bundled data/sample_turntable.csv");
  cmd->add_option("--method", options->method,
                  "Method: TC, BC, ABC, EABC (the paper's: each quadrant's matrix in its "
                  "quadrant), EABC-blend (quadrant matrices blended near the edges: continuous "
                  "toolface), EABC-mean (their mean) or LS")
      ->capture_default_str();
  cmd->add_option("--format", options->format, "Output format: text, json or cpp (docs/output.md)")
      ->capture_default_str();
  add_data_options(*cmd, options->data);
  cmd->callback([options] { run_calibrate(*options); });
}

}  // namespace balcal::cli
