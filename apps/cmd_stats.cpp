// `balcal stats`: the paper's error tables (Tables 1–3) per method and inclination set.

#include <iostream>
#include <sstream>

#include "calibration_file.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "input_error.hpp"
#include "output_file.hpp"
#include "plot_svg.hpp"
#include "report.hpp"
#include "stored_evaluation.hpp"

namespace balcal::cli {

namespace {

struct StatsOptions {
  DataOptions data;
  std::string methods = "TC,ABC,EABC";
  std::string format = "text";
  std::string baseline;
  std::string plot_dir;
  std::string unit = std::string(app::default_reading_unit);
  std::string interpolation = "linear";
};

/// `stats SESSION.csv --cal tool.json`: the stored calibration on this session, held out.
void run_stored(const StatsOptions& o, app::ReportFormat format) {
  app::StoredUse use = app::StoredUse::interpolate;
  if (o.interpolation == "nearest") {
    use = app::StoredUse::nearest;
  } else if (o.interpolation != "linear") {
    throw app::InputError("--interpolation", 0, "",
                          "expected 'linear' or 'nearest', got '" + o.interpolation + "'");
  }
  const app::CalibrationFile file = app::read_calibration_file(o.data.cal_file);
  app::require_unit(file, o.data.cal_file, o.unit);
  DataOptions data = o.data;
  data.cal_file.clear();
  const app::Dataset session = load_dataset(data);
  const app::StoredEvaluation evaluation =
      app::evaluate_stored(session, file, o.data.cal_file, use,
                           parse_cal_inclination(o.data.cal_inclination), o.data.set_tolerance_deg);
  std::ostringstream text;
  app::write_stored_report(text, evaluation, format);
  std::cout << text.str() << std::flush;
}

/// A method unavailable on some sets is reported in its table; one that runs on no set at all
/// (e.g. TC without its positions in the file) is bad input: exit 2, nothing on stdout.
void require_each_method_runs(const app::Evaluation& evaluation) {
  const std::size_t sets = evaluation.set_inclinations_deg.size();
  for (std::size_t m = 0; m < evaluation.methods.size(); ++m) {
    bool any = false;
    for (std::size_t s = 0; s < sets; ++s) any = any || evaluation.at(m, s).available;
    if (!any) {
      throw app::InputError(
          evaluation.source, 0, "",
          std::string(app::method_name(evaluation.methods[m])) +
              " cannot run on any set: " + evaluation.at(m, 0).unavailable_reason);
    }
  }
}

void run_stats(const StatsOptions& o) {
  const auto format = app::parse_report_format(o.format);
  if (!format) {
    throw app::InputError("--format", 0, "",
                          "unknown format '" + o.format + "' (text, md, csv, json)");
  }
  app::ReportOptions report;
  report.format = *format;
  if (!o.data.cal_file.empty() && app::looks_like_calibration_file(o.data.cal_file)) {
    run_stored(o, *format);
    return;
  }
  if (!o.baseline.empty()) {
    report.baseline = app::parse_method(o.baseline);
    if (!report.baseline)
      throw app::InputError("--baseline", 0, "", "unknown method '" + o.baseline + "'");
  }
  const app::Evaluation evaluation = load_and_evaluate(o.data, parse_methods(o.methods));
  require_each_method_runs(evaluation);

  // Build the whole report before printing anything: bad input leaves stdout empty.
  std::ostringstream text;
  app::write_stats_report(text, evaluation, report);
  if (!o.plot_dir.empty()) app::write_plots(evaluation, o.plot_dir);
  app::standard_output() << text.str();
}

}  // namespace

void add_stats_command(CLI::App& app) {
  auto options = std::make_shared<StatsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "stats",
      "Error tables per method and inclination set (the paper's Tables 1-3): mean, peak-to-peak "
      "and standard deviation of the inclination and toolface errors, degrees, then a comparison "
      "of the methods in percent.\n"
      "With --cal tool.json (a calibration file, `balcal calibrate -o`): that stored "
      "calibration evaluated on the session instead, held out, beside the file's in-sample "
      "figures (docs/calibration-file.md).\n"
      "Example: balcal stats data/sample_turntable.csv --methods TC,ABC,EABC,EABC-mean --format "
      "md");
  cmd->add_option("files", options->data.files,
                  "Turntable CSV files (docs/csv.md); several files are merged. Default: the "
                  "bundled data/sample_turntable.csv");
  cmd->add_option("--methods", options->methods,
                  "Comma-separated methods: TC, BC, ABC, EABC, EABC-blend, EABC-mean, LS")
      ->capture_default_str();
  cmd->add_option("--format", options->format,
                  "Output format: text, md, csv or json (docs/output.md)")
      ->capture_default_str();
  cmd->add_option("--baseline", options->baseline,
                  "Compare every method with this one; default: each method with the one listed "
                  "before it (ABC vs TC, EABC vs ABC, as the paper does)");
  cmd->add_option(
      "--plot", options->plot_dir,
      "Also write SVG figures into this directory: dI and dT against toolface per method "
      "(the paper's Figs. 1, 2, 4) and bar charts comparing the methods (Figs. 3, 5)");
  add_data_options(*cmd, options->data);
  cmd->add_option("--unit", options->unit,
                  "With --cal tool.json: the unit of the session's raw readings; must equal the "
                  "calibration file's")
      ->capture_default_str();
  cmd->add_option("--interpolation", options->interpolation,
                  "With --cal tool.json of several sets: 'linear' (the matrices interpolated in "
                  "inclination, as apply uses them) or 'nearest' (the nearest set's)")
      ->capture_default_str();
  cmd->callback([options] { run_stats(*options); });
}

}  // namespace balcal::cli
