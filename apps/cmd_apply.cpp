// `balcal apply`: replays a survey log through a correction calibrated as `balcal calibrate`
// does (docs/apply.md).

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <unistd.h>

#include "balcal/batch.hpp"
#include "calibration/apply.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"

namespace balcal::cli {

namespace {

/// The settings of app::ApplyOptions and app::require_unit() that their checks name.
constexpr std::array<SettingOption, 4> apply_settings{{{"keep", "--keep"},
                                                       {"scalar", "--scalar"},
                                                       {"temperature_c", "--temperature"},
                                                       {"unit", "--unit"}}};

struct ApplyCommandOptions {
  std::string log;
  std::string output;
  std::string method;  ///< empty: EABC for a turntable CSV, a calibration file's own
  std::string scalar = "double";
  std::string keep;
  std::string cal_file;
  std::string threads = "0";
  std::string unit = std::string(app::default_reading_unit);
  bool cal_inclination_given = false;
  std::string isa = "auto";
  std::string temperature;  ///< --temperature, °C; empty: not given
  DataOptions data;
};

std::vector<std::string> split_keep(const std::string& text) {
  std::vector<std::string> names;
  if (text.empty()) return names;
  std::stringstream in(text);
  std::string field;
  while (std::getline(in, field, ',')) {
    // Trimmed as the log's header names are.
    const std::string name(app::csv::trim(field));
    if (name.empty()) throw app::InputError("--keep", 0, "", "empty column name in '" + text + "'");
    if (std::find(names.begin(), names.end(), name) != names.end())
      throw app::InputError("--keep", 0, "", "column '" + name + "' given twice");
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
  // TC is calibrated from x-up, y-up and z-up alone: no set, and --cal-inclination is ignored.
  if (method == app::Method::TC) {
    data.cal_inclination = "per-set";
    return calibrate_method(data, method).entries.front().correction;
  }
  if (data.cal_inclination == "per-set") {
    throw app::InputError("--cal-inclination", 0, "",
                          "apply needs one correction for the whole log: give an inclination X "
                          "(degrees) or 'lowest', not 'per-set'");
  }
  if (data.cal_inclination == "lowest") {
    DataOptions quiet = data;  // the file is read again below, with its warnings
    quiet.print_warnings = false;
    const app::Dataset dataset = load_dataset(quiet);
    if (dataset.sets.empty()) {
      throw app::InputError(data.files.front(), 0, "",
                            "no inclination set to calibrate 'lowest' from; give "
                            "--cal-inclination X (degrees)");
    }
    double lowest = dataset.sets.front().inclination_deg;
    for (const auto& set : dataset.sets) lowest = std::min(lowest, set.inclination_deg);
    data.cal_inclination = fmt::format("{:.17g}", lowest);
  } else if (!parse_inclination_option(data.cal_inclination)) {
    throw app::InputError("--cal-inclination", 0, "",
                          "expected an inclination in degrees (0 to 180) or 'lowest', got '" +
                              data.cal_inclination + "'");
  }
  return calibrate_method(data, method).entries.front().correction;
}

/// What corrects the log: one correction, or a table when a calibration file has several sets.
struct ApplyCorrection {
  balcal::Correction<double> correction;
  std::unique_ptr<app::AppCorrectionTable> table;
  /// A calibration file with a temperature grid: the table over temperature × inclination.
  std::unique_ptr<app::AppTemperatureTable> temperature_table;
  std::unique_ptr<app::CalibrationFile> file;  ///< when --cal is a calibration file
};

/// --cal is a calibration file (balcal calibrate -o) or a turntable CSV calibrated here.
ApplyCorrection obtain_correction(const ApplyCommandOptions& o, const DataOptions& data) {
  ApplyCorrection out;
  if (!app::looks_like_calibration_file(o.cal_file)) {
    out.correction = resolve_correction(data, o.method.empty() ? "EABC" : o.method);
    return out;
  }
  out.file = std::make_unique<app::CalibrationFile>(app::read_calibration_file(o.cal_file));
  const app::CalibrationFile& file = *out.file;
  naming_options(apply_settings, [&] { app::require_unit(file, o.cal_file, o.unit); });
  if (!o.method.empty() && app::method_name(parse_one_method(o.method)) != file.method) {
    throw app::InputError("--method", 0, "",
                          fmt::format("{} differs from the calibration file's method {} ({})",
                                      o.method, file.method, o.cal_file));
  }
  if (!file.temperature_grid_c.empty()) {
    if (o.cal_inclination_given) {
      throw app::InputError("--cal-inclination", 0, "",
                            "the calibration file " + o.cal_file +
                                " has a temperature grid: it is applied as its table over "
                                "temperature and inclination, without --cal-inclination");
    }
    out.temperature_table = app::make_temperature_table(file, o.cal_file);
    out.correction = out.temperature_table->row(0).correction(0);
    return out;
  }
  if (o.cal_inclination_given) {
    double x = 0;
    if (data.cal_inclination == "lowest") {
      x = -1;
    } else if (const std::optional<double> inclination =
                   parse_inclination_option(data.cal_inclination)) {
      x = *inclination;
    } else {
      throw app::InputError("--cal-inclination", 0, "",
                            "expected an inclination in degrees (0 to 180) or 'lowest', got '" +
                                data.cal_inclination + "'");
    }
    out.correction = app::nearest_set(file, x).correction;
    return out;
  }
  out.table = app::make_correction_table(file, o.cal_file);
  out.correction = out.table->correction(0);
  if (out.table->size() == 1) out.table.reset();
  return out;
}

/// A note on stderr when rows were solved outside the table (never an error: the end set's
/// matrices are the best available there).
void report_table_rows(const ApplyCorrection& c, const app::TableRowCounts& counts) {
  if (!c.table && !c.temperature_table) return;
  if (c.temperature_table) {
    const app::AppTemperatureTable& t = *c.temperature_table;
    if (counts.temperature_below + counts.temperature_above > 0) {
      std::cerr << fmt::format(
          "balcal: note: {} rows below {} °C and {} above {} °C (outside the calibration's "
          "temperatures) were corrected with the end temperature's matrices (clamped)\n",
          counts.temperature_below, t.temperature_c(0), counts.temperature_above,
          t.temperature_c(t.size() - 1));
    }
    if (counts.below + counts.above > 0) {
      std::cerr << fmt::format(
          "balcal: note: {} rows below and {} above the calibration's inclinations (at their "
          "temperature) were corrected with the end set's matrices\n",
          counts.below, counts.above);
    }
  } else if (counts.below + counts.above > 0) {
    const app::AppCorrectionTable& t = *c.table;
    std::cerr << fmt::format(
        "balcal: note: {} rows below {}° and {} above {}° (outside the calibration's "
        "inclinations) were corrected with the end set's matrices\n",
        counts.below, t.inclination_deg(0), counts.above, t.inclination_deg(t.size() - 1));
  }
  if (counts.not_converged > 0) {
    std::cerr << fmt::format(
        "balcal: note: {} rows did not converge in {} passes through the table\n",
        counts.not_converged, balcal::default_table_max_passes);
  }
}

std::string errno_text() { return errno != 0 ? std::strerror(errno) : "unknown error"; }

/// A std::streambuf writing into a C FILE (the unnamed temporary file of std::tmpfile()).
class SpoolBuffer : public std::streambuf {
 public:
  explicit SpoolBuffer(std::FILE* f) : f_(f) {}

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    return std::fputc(c, f_) == EOF ? traits_type::eof() : c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    return static_cast<std::streamsize>(std::fwrite(s, 1, static_cast<std::size_t>(n), f_));
  }

 private:
  std::FILE* f_;
};

void run_apply(const ApplyCommandOptions& o) {
  app::ApplyOptions options;
  options.threads = static_cast<unsigned>(
      parse_count(o.threads, "--threads", balcal::max_batch_threads, "threads"));
  options.solver = &parse_isa(o.isa);
  options.keep = split_keep(o.keep);
  options.temperature_c = parse_temperature_option(o.temperature);
  options.scalar = parse_choice<app::ApplyScalar>(
      o.scalar, "--scalar", {{"double", app::ApplyScalar::f64}, {"float", app::ApplyScalar::f32}});
  if (o.data.cal_inclination == "lowest" && o.method != "TC")
    app::refuse_stdin(o.cal_file, "--cal",
                      "with --cal-inclination lowest the file is read twice (for its lowest set, "
                      "then to calibrate)");
  // Calibrate first: a bad calibration file fails before any output exists.
  DataOptions data = o.data;
  data.files = {o.cal_file};
  const ApplyCorrection resolved = obtain_correction(o, data);
  const balcal::Correction<double>& correction = resolved.correction;
  app::TableRowCounts table_rows;

  app::InputFile log(o.log);
  if (!o.output.empty()) {
    // A temporary file next to OUT, renamed only on success: a failed run leaves OUT as it was.
    app::OutputFile out(o.output);
    naming_options(apply_settings, [&] {
      (void)app::apply_log(log.stream(), log.name(), correction, options, out.stream(),
                           resolved.table.get(), &table_rows, resolved.temperature_table.get());
    });
    out.commit();
    report_table_rows(resolved, table_rows);
    return;
  }

  // stdout cannot be taken back: the output goes to an unnamed temporary file first and is
  // copied to stdout only when the whole log has been read and solved (one pass, so a log that
  // changes while it is read cannot leave half an output).
  std::FILE* spool = std::tmpfile();
  if (spool == nullptr) throw app::OutputError("cannot create a temporary file: " + errno_text());
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> spool_owner(spool, &std::fclose);
  {
    SpoolBuffer buffer(spool);
    std::ostream out(&buffer);
    naming_options(apply_settings, [&] {
      (void)app::apply_log(log.stream(), log.name(), correction, options, out, resolved.table.get(),
                           &table_rows, resolved.temperature_table.get());
    });
    out.flush();
    if (!out || std::fflush(spool) != 0)
      throw app::OutputError("temporary file: write failed: " + errno_text());
  }
  std::rewind(spool);
  std::array<char, 1 << 16> chunk{};
  std::size_t n = 0;
  std::ostream& stdout_stream = app::standard_output();
  while ((n = std::fread(chunk.data(), 1, chunk.size(), spool)) > 0) {
    stdout_stream.write(chunk.data(), static_cast<std::streamsize>(n));
    if (!stdout_stream) break;
  }
  if (std::ferror(spool) != 0) throw app::OutputError("temporary file: read failed");
  app::finish_stdout();
  report_table_rows(resolved, table_rows);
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
      "empty field unless the status is ok), status (ok, toolface_undefined, zero_vector, "
      "non_finite_input; both angles empty for the last two); each angle the shortest text that "
      "reads back to the computed double (or float).\n"
      "The correction is the one stored in the --cal calibration file (with several sets, the "
      "table interpolated at each row's inclination; with a temperature grid also at each row's "
      "temperature_c or --temperature C, clamped outside the grid and counted on stderr), or for "
      "a turntable CSV the one `balcal "
      "calibrate --method M --cal-inclination X` prints. Bad input: exit 2 and no output "
      "(docs/apply.md).\n"
      "Example: balcal apply log.csv --cal tool.json --keep time -o attitudes.csv");
  cmd->add_option("log", options->log, "Survey log CSV (a file, a pipe, or '-': standard input)")
      ->required();
  cmd->add_option("--cal", options->cal_file,
                  "A calibration file (`balcal calibrate ... -o tool.json`, "
                  "docs/calibration-file.md), used as stored: its one correction, or with several "
                  "sets the table interpolated at each row's inclination. Or a turntable "
                  "calibration CSV (docs/csv.md), calibrated as `balcal calibrate FILE` does")
      ->required();
  cmd->add_option("--method", options->method,
                  "Method: TC, BC, ABC, EABC (the paper's: each quadrant's matrix in its "
                  "quadrant), EABC-blend (quadrant matrices blended near the edges: continuous "
                  "toolface), EABC-mean (their mean) or LS; with a turntable CSV the default is "
                  "EABC, with a calibration file its method (a different one is refused)")
      ->capture_default_str();
  cmd->add_option("--unit", options->unit,
                  "Unit of the log's raw readings ax, ay, az (e.g. V, g, counts); must equal a "
                  "calibration file's unit")
      ->capture_default_str();
  cmd->add_option("--cal-inclination", options->data.cal_inclination,
                  "One correction for the whole log: from the set nearest this inclination "
                  "(degrees), or 'lowest': the lowest set (ignored by TC). The default for a "
                  "turntable CSV; with a calibration file of several sets, the default is the "
                  "interpolated table")
      ->capture_default_str()
      ->each([options](const std::string&) { options->cal_inclination_given = true; });
  cmd->add_option("--temperature", options->temperature,
                  "Sensor temperature of every row, degrees C (-60 to 300), for a log without a "
                  "temperature_c column when the calibration file has a temperature grid "
                  "(required then; refused otherwise). A log with the column is corrected at "
                  "each row's temperature")
      ->type_name("C");
  cmd->add_option("--tc-cal", options->data.cal_file,
                  "Take TC's calibration positions from this CSV instead of the --cal file (as "
                  "`balcal calibrate --cal`)");
  add_tolerance_options(*cmd, options->data);
  cmd->add_option("--scalar", options->scalar,
                  "Scalar type of the correction and the solve: double or float")
      ->capture_default_str();
  cmd->add_option("--threads", options->threads,
                  "Threads parsing, solving and formatting the log (0 to 64); 0: the hardware's "
                  "concurrency. The output is identical for any count")
      ->type_name("N")
      ->capture_default_str();
  add_isa_option(*cmd, options->isa);
  cmd->add_option("--keep", options->keep,
                  "Comma-separated log columns copied verbatim (spaces around a field trimmed) "
                  "before the computed columns, in this order");
  cmd->add_option("-o,--output", options->output,
                  "Output CSV (a regular file, never an input, a link or a device); written to a "
                  "temporary file next to it and renamed on success. Default: stdout, after the "
                  "whole log is solved");
  cmd->callback([options] { run_apply(*options); });
}

}  // namespace balcal::cli
