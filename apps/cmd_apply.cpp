// `balcal apply`: replays a survey log through a correction calibrated as `balcal calibrate`
// does (docs/apply.md).

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>
#include <unistd.h>

#include "apply.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "input_error.hpp"

namespace balcal::cli {

namespace {

struct ApplyCommandOptions {
  std::string log;
  std::string output;
  std::string method;
  std::string scalar = "double";
  std::string keep;
  std::string cal_file;
  unsigned threads = 0;
  DataOptions data;
};

std::vector<std::string> split_keep(const std::string& text) {
  std::vector<std::string> names;
  if (text.empty()) return names;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name.empty()) throw app::InputError("--keep", 0, "", "empty column name in '" + text + "'");
    names.push_back(name);
  }
  if (text.back() == ',')
    throw app::InputError("--keep", 0, "", "trailing comma in '" + text + "'");
  return names;
}

/// The one correction of the run. --cal-inclination 'lowest' (the default) picks the lowest set
/// of the calibration file, where a method's near-vertical behaviour matters most.
balcal::Correction<double> resolve_correction(DataOptions data, const std::string& method_name) {
  const app::Method method = parse_one_method(method_name);
  if (data.cal_inclination == "per-set") {
    throw app::InputError("--cal-inclination", 0, "",
                          "apply needs one correction for the whole log: give an inclination X "
                          "(degrees) or 'lowest', not 'per-set'");
  }
  if (data.cal_inclination == "lowest") {
    const app::Dataset dataset = load_dataset(data);
    double lowest = 180;
    for (const auto& set : dataset.sets) lowest = std::min(lowest, set.inclination_deg);
    data.cal_inclination = fmt::format("{:.17g}", lowest);
  }
  return calibrate_method(data, method).entries.front().correction;
}

void remove_quietly(const std::filesystem::path& p) {
  std::error_code ignored;
  std::filesystem::remove(p, ignored);
}

void run_apply(const ApplyCommandOptions& o) {
  app::ApplyOptions options;
  options.threads = o.threads;
  options.keep = split_keep(o.keep);
  if (o.scalar == "double") {
    options.scalar = app::ApplyScalar::f64;
  } else if (o.scalar == "float") {
    options.scalar = app::ApplyScalar::f32;
  } else {
    throw app::InputError("--scalar", 0, "",
                          "expected 'double' or 'float', got '" + o.scalar + "'");
  }
  if (o.log == "-")
    throw app::InputError("-", 0, "", "reading the log from stdin is not supported; give a file");
  // Calibrate first: a bad calibration file fails before any output exists.
  DataOptions data = o.data;
  data.files = {o.cal_file};
  const balcal::Correction<double> correction = resolve_correction(data, o.method);

  const auto open_log = [&o] {
    std::ifstream in(o.log, std::ios::binary);
    if (!in) throw app::InputError(o.log, 0, "", "cannot open the file for reading");
    return in;
  };

  if (!o.output.empty()) {
    // A temporary file next to OUT, renamed only on success: a failed run leaves no OUT.
    const std::filesystem::path target(o.output);
    std::filesystem::path temp = target;
    temp += ".tmp." + std::to_string(::getpid());
    try {
      std::ifstream in = open_log();
      std::ofstream out(temp, std::ios::binary | std::ios::trunc);
      if (!out) throw app::InputError(o.output, 0, "", "cannot open for writing");
      (void)app::apply_log(in, o.log, correction, options, out);
      out.flush();
      if (!out) throw app::InputError(o.output, 0, "", "write failed");
      out.close();
      std::error_code ec;
      std::filesystem::rename(temp, target, ec);
      if (ec) throw app::InputError(o.output, 0, "", "cannot write: " + ec.message());
    } catch (...) {
      remove_quietly(temp);
      throw;
    }
    return;
  }

  // stdout cannot be taken back: a first pass only parses the whole log, so bad input leaves
  // stdout empty. That needs a file that can be read twice.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.log, ec)) {
    if (!std::filesystem::exists(o.log, ec))
      throw app::InputError(o.log, 0, "", "cannot open the file for reading");
    throw app::InputError(o.log, 0, "",
                          "not a regular file: writing to stdout reads the log twice (validate, "
                          "then solve); use -o OUT.csv for a pipe");
  }
  {
    std::ifstream in = open_log();
    (void)app::validate_log(in, o.log, options);
  }
  std::ifstream in = open_log();
  (void)app::apply_log(in, o.log, correction, options, std::cout);
  std::cout.flush();
}

}  // namespace

void add_apply_command(CLI::App& app) {
  auto options = std::make_shared<ApplyCommandOptions>();
  options->data.cal_inclination = "lowest";
  CLI::App* cmd = app.add_subcommand(
      "apply",
      "Replay a survey log through a correction: per row of LOG.csv, the corrected inclination "
      "and toolface (degrees) and the solve status.\n"
      "Input: a CSV with a header row naming at least ax, ay, az (any order; other columns are "
      "ignored unless --keep names them): raw accelerometer readings M in the unit of the "
      "calibration file (volts, counts or g; only the unit must match). '#' comments, blank lines, "
      "CRLF and a UTF-8 BOM are accepted as in turntable files (docs/csv.md).\n"
      "Output: the --keep columns, then inclination_deg (0 to 180), toolface_deg ([0, 360); an "
      "empty field when the status is toolface_undefined), status (ok, toolface_undefined, "
      "zero_vector, non_finite_input); 17 significant digits in double, 9 in float.\n"
      "The correction is the one `balcal calibrate --method M --cal-inclination X` prints for "
      "the --cal file. Bad input: exit 2 and no output (docs/apply.md).\n"
      "Example: balcal apply log.csv --cal data/sample_turntable.csv --method EABC-sector "
      "--cal-inclination 1.2 --keep time -o attitudes.csv");
  cmd->add_option("log", options->log, "Survey log CSV (a file; stdin is not accepted)")
      ->required();
  cmd->add_option("--cal", options->cal_file,
                  "Turntable calibration CSV (docs/csv.md), as `balcal calibrate FILE`")
      ->required();
  cmd->add_option("--method", options->method, "Method: TC, BC, ABC, EABC, EABC-sector or LS")
      ->required();
  cmd->add_option("--cal-inclination", options->data.cal_inclination,
                  "Calibrate from the set nearest this inclination (degrees), or 'lowest': the "
                  "lowest set of the calibration file (ignored by TC)")
      ->capture_default_str();
  cmd->add_option("--tc-cal", options->data.cal_file,
                  "Take TC's calibration positions from this CSV instead of the --cal file (as "
                  "`balcal calibrate --cal`)");
  add_tolerance_options(*cmd, options->data);
  cmd->add_option("--scalar", options->scalar,
                  "Scalar type of the correction and the solve: double or float")
      ->capture_default_str();
  cmd->add_option("--threads", options->threads,
                  "Threads for the solve; 0: the hardware's concurrency. The output is identical "
                  "for any count")
      ->capture_default_str();
  cmd->add_option("--keep", options->keep,
                  "Comma-separated log columns copied verbatim (spaces around a field trimmed) "
                  "before the computed columns, in this order");
  cmd->add_option("-o,--output", options->output,
                  "Output CSV; written to a temporary file next to it and renamed on success. "
                  "Default: stdout");
  cmd->callback([options] { run_apply(*options); });
}

}  // namespace balcal::cli
