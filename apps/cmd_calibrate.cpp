// `balcal calibrate`: the correction matrices of one method, for people and for firmware.

#include <algorithm>
#include <array>
#include <iostream>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "calibration/calibration_export.hpp"
#include "calibration/calibration_file.hpp"
#include "calibration/firmware_export.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "io/temperature_groups.hpp"
#include "report/report.hpp"

namespace balcal::cli {

namespace {

/// The arguments of app::write_firmware_header() and app::make_calibration_file() that their
/// checks name.
constexpr std::array<SettingOption, 3> calibrate_settings{
    {{"name", "--name"},
     {"format", "--format"},
     {"temperature_tolerance_c", "--temperature-tolerance"}}};

/// What --format asks of `balcal calibrate`: an export of the matrices (docs/output.md) or a
/// firmware header with the whole table and its applier (docs/calibration-file.md).
enum class CalibrateFormat { text, json, cpp_data, firmware_cpp, firmware_c };

/// --format: text, json, cpp (or c++, hpp, header), c or cpp-data. Throws InputError
/// (parse_choice()).
CalibrateFormat parse_calibrate_format(const std::string& text) {
  return parse_choice<CalibrateFormat>(text, "--format",
                                       {{"text", CalibrateFormat::text},
                                        {"json", CalibrateFormat::json},
                                        {"cpp", CalibrateFormat::firmware_cpp},
                                        {"c", CalibrateFormat::firmware_c},
                                        {"cpp-data", CalibrateFormat::cpp_data},
                                        {"c++", CalibrateFormat::firmware_cpp},
                                        {"hpp", CalibrateFormat::firmware_cpp},
                                        {"header", CalibrateFormat::firmware_cpp}});
}

struct CalibrateOptions {
  DataOptions data;
  std::string method = "EABC";
  std::string format;  ///< empty: text on stdout, the calibration file with -o
  std::string output;
  std::string unit = std::string(app::default_reading_unit);
  std::string serial;
  std::string scalar = "double";
  std::string name = "balcal_cal";
  double temperature_tolerance_c = app::default_temperature_tolerance_c;
  std::string temperature_fit = "linear";
};

/// The calibration file's content (the method on every set, with the unit and provenance) and the
/// data's plausibility warnings.
struct CalibrationFileRun {
  app::CalibrationFile file;
  std::vector<std::string> warnings;
};

/// The calibration over temperature (docs/calibration-file.md) when the turntable files have a
/// temperature_c column holding two or more soak temperatures: each temperature's positions
/// evaluated apart, the grid named on stderr. nullopt: no temperature column or one
/// temperature. The files as read are then left in `plain` when they read the same without the
/// split (or standard input was among them: read_temperature_groups()), so that the caller does
/// not read them again.
std::optional<CalibrationFileRun> temperature_calibration_file(
    const CalibrateOptions& o, app::Method method, const app::CalibrationFileInfo& info,
    std::vector<app::TurntableData>& plain) {
  const double tolerance = o.temperature_tolerance_c;
  std::vector<app::TemperatureGroup> groups =
      read_temperature_groups(o.data, tolerance, plain, "temperature grid");
  if (groups.size() < 2) return std::nullopt;
  const std::vector<app::TemperatureEvaluation> evaluations =
      evaluate_by_temperature(o.data, {method}, std::move(groups), load_tc_source(o.data));
  std::vector<std::string> warnings;
  for (const app::TemperatureEvaluation& t : evaluations)
    warnings.insert(warnings.end(), t.evaluation.warnings.begin(), t.evaluation.warnings.end());
  return CalibrationFileRun{
      naming_options(
          calibrate_settings,
          [&] { return app::make_calibration_file(evaluations, method, info, tolerance); }),
      warnings};
}

/// The calibration file of the options, before its fit in temperature is chosen.
CalibrationFileRun calibration_file_as_calibrated(const CalibrateOptions& o) {
  if (o.unit.empty()) throw app::InputError("--unit", 0, "", "empty unit");
  const app::Method method = parse_one_method(o.method);
  app::CalibrationFileInfo info;
  info.unit = o.unit;
  info.serial = o.serial;
  info.sources = o.data.files.empty() ? std::vector<std::string>{sample_data_path()} : o.data.files;
  if (!o.data.cal_file.empty()) info.sources.push_back(o.data.cal_file);
  for (const std::string& source : info.sources)
    app::refuse_stdin(source, "calibrate -o, --format cpp|c",
                      "the calibration file and the firmware header record "
                      "the SHA-256 of every source file");
  (void)parse_cal_inclination(o.data.cal_inclination);  // a bad option fails before any read
  std::vector<app::TurntableData> plain;
  if (std::optional<CalibrationFileRun> run = temperature_calibration_file(o, method, info, plain))
    return std::move(*run);
  // One soak temperature, or standard input: the files read as one data set.
  const app::Dataset dataset =
      plain.empty() ? load_dataset(o.data) : build_checked_dataset(std::move(plain), o.data);
  const std::optional<app::Dataset> tc_source = load_tc_source(o.data);
  if (method == app::Method::TC) {
    // A file of x-up, y-up and z-up alone has no set to evaluate; TC calibrates from it.
    const app::CalibrationExport tc = calibrate_method(o.data, method, dataset, tc_source);
    if (tc.entries.size() == 1 && tc.entries.front().set_inclination_deg == 0.0)
      return {app::make_calibration_file(tc.entries.front().correction, method, info), tc.warnings};
  }
  const app::Evaluation evaluation = evaluate_loaded(o.data, {method}, dataset, tc_source);
  return {app::make_calibration_file(evaluation, method, info), evaluation.warnings};
}

/// The calibration file of the options (the fit in temperature of --temperature-fit).
CalibrationFileRun calibration_file_of(const CalibrateOptions& o) {
  const int degree = parse_temperature_fit(o.temperature_fit);  // fails before any read
  CalibrationFileRun run = calibration_file_as_calibrated(o);
  app::set_temperature_polynomial(run.file, degree, "--temperature-fit");
  return run;
}

/// `text` to -o (all or nothing, never onto an input), or to stdout.
void emit(const CalibrateOptions& o, const std::string& text) {
  if (!o.output.empty()) {
    app::write_output_file(o.output, text);
    return;
  }
  app::standard_output() << text;
}

void run_calibrate(const CalibrateOptions& o) {
  check_temperature_tolerance(o.temperature_tolerance_c);
  if (!o.output.empty() && o.format.empty()) {
    std::ostringstream text;
    app::write_calibration_file(text, calibration_file_of(o).file);
    emit(o, text.str());
    return;
  }
  const CalibrateFormat format =
      o.format.empty() ? CalibrateFormat::text : parse_calibrate_format(o.format);
  const bool firmware_c = format == CalibrateFormat::firmware_c;
  if (firmware_c || format == CalibrateFormat::firmware_cpp) {
    const auto scalar = parse_choice<app::FirmwareScalar>(
        o.scalar, "--scalar",
        {{"double", app::FirmwareScalar::f64}, {"float", app::FirmwareScalar::f32}});
    const CalibrationFileRun run = calibration_file_of(o);
    std::ostringstream text;
    app::write_warning_comments(text, run.warnings);
    naming_options(calibrate_settings, [&] {
      app::write_firmware_header(text, run.file,
                                 firmware_c ? app::FirmwareLanguage::c : app::FirmwareLanguage::cpp,
                                 scalar, o.name);
    });
    emit(o, text.str());
    return;
  }
  if (parse_temperature_fit(o.temperature_fit) > 0) {
    throw app::InputError("--temperature-fit", 0, "",
                          "only with -o (the calibration file) or --format cpp|c");
  }
  const app::Method method = parse_one_method(o.method);
  const app::CalibrationExport calibration = calibrate_method(o.data, method);
  std::ostringstream text;
  app::write_calibration(text, calibration,
                         format == CalibrateFormat::json       ? app::CalibrationFormat::json
                         : format == CalibrateFormat::cpp_data ? app::CalibrationFormat::cpp
                                                               : app::CalibrationFormat::text);
  emit(o, text.str());
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Correction matrices of one method with their condition numbers: per inclination set "
      "(--cal-inclination per-set) or one for all sets (--cal-inclination X). --format cpp writes "
      "a C++ header with constexpr arrays for a firmware build.\n"
      "Example: balcal calibrate data/sample_turntable.csv --method EABC --unit V --serial "
      "T-042 -o tool.json");
  cmd->add_option("files", options->data.files,
                  "Turntable CSV files (docs/csv.md); several files are merged. Default: the "
                  "bundled data/sample_turntable.csv");
  cmd->add_option("--method", options->method,
                  "Method: TC, BC, ABC, EABC (the paper's: each quadrant's matrix in its "
                  "quadrant), EABC-blend (quadrant matrices blended near the edges: continuous "
                  "toolface), EABC-mean (their mean) or LS")
      ->capture_default_str();
  cmd->add_option("--format", options->format,
                  "Output format: text, json (docs/output.md); cpp or c: the whole table with its "
                  "applier as a self-contained C++17 or C99 header for firmware "
                  "(docs/calibration-file.md; data of several soak temperatures: the grid, "
                  "solve(m, temperature_c) with the temperature in degrees C); cpp-data: the "
                  "matrices only as C++ constants. "
                  "Default: text on stdout; with -o and no --format, the calibration file");
  cmd->add_option("--scalar", options->scalar,
                  "cpp and c: the scalar of the firmware header, double or float")
      ->capture_default_str();
  cmd->add_option("--name", options->name,
                  "cpp and c: the C++ namespace, or the prefix of every C identifier")
      ->capture_default_str();
  cmd->add_option("-o,--output", options->output,
                  "Write to this file (through a temporary file and a rename). Without --format: "
                  "the versioned calibration file that `balcal apply --cal` and `balcal stats "
                  "--cal` read (docs/calibration-file.md)");
  cmd->add_option("--unit", options->unit,
                  "Unit of the raw readings ax, ay, az in the turntable files (e.g. V, g, counts), "
                  "stored in the calibration file; apply and stats refuse a log declared in "
                  "another unit")
      ->capture_default_str();
  cmd->add_option("--serial", options->serial,
                  "Tool or sensor serial number, stored in the calibration file");
  add_temperature_tolerance_option(*cmd, options->temperature_tolerance_c,
                                   "calibrated apart (with -o or --format cpp|c)");
  cmd->add_option("--temperature-fit", options->temperature_fit,
                  "Data of several soak temperatures, with -o or --format cpp|c: how the "
                  "calibration combines them between and at the soak temperatures. linear: "
                  "piecewise linear between neighbouring temperatures, exact at each; poly1, "
                  "poly2, poly3: every matrix element a least-squares polynomial of that degree "
                  "over all temperatures (needs degree + 1 or more temperatures; smooths the "
                  "calibrations' noise, follows curvature; docs/temperature.md)")
      ->capture_default_str();
  add_data_options(*cmd, options->data);
  cmd->callback([options] { run_calibrate(*options); });
}

}  // namespace balcal::cli
