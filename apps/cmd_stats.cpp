// `balcal stats`: the paper's error tables (Tables 1–3) per method and inclination set.

#include <array>
#include <iostream>
#include <sstream>

#include "calibration/calibration_file.hpp"
#include "calibration/stored_evaluation.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "report/plot_svg.hpp"
#include "report/report.hpp"

namespace balcal::cli {

namespace {

/// The settings of app::ReportOptions, the stored evaluation (evaluate_stored(),
/// write_stored_report(), require_unit()) and the plots (write_plots()) that their checks name.
constexpr std::array<SettingOption, 8> stats_settings{{{"baseline", "--baseline"},
                                                       {"format", "--format"},
                                                       {"calibration", "--cal"},
                                                       {"single_deg", "--cal-inclination"},
                                                       {"use", "--interpolation"},
                                                       {"temperature_c", "--temperature"},
                                                       {"unit", "--unit"},
                                                       {"plot_directory", "--plot"}}};

struct StatsOptions {
  DataOptions data;
  std::string methods = "TC,ABC,EABC";
  std::string format = "text";
  std::string baseline;
  std::string plot_dir;
  std::string unit = std::string(app::default_reading_unit);
  std::string interpolation = "linear";
  double temperature_tolerance_c = app::default_temperature_tolerance_c;
  std::string temperature;  ///< --temperature, °C; empty: not given
};

/// The session of `stats --cal tool.json` as StoredSessions: per soak temperature when its files
/// hold several, or when the calibration has a temperature grid (then each part is headed by its
/// temperature: the group's, or `temperature_c` for a session without the column); else one
/// part without temperature, read as every session is.
std::vector<app::StoredSession> stored_session(const StatsOptions& o, const DataOptions& data,
                                               const app::CalibrationFile& file,
                                               std::optional<double> temperature_c) {
  std::vector<app::TurntableData> plain;
  std::vector<app::TemperatureGroup> groups =
      read_temperature_groups(data, o.temperature_tolerance_c, plain, "session");
  const bool grid = !file.temperature_grid_c.empty();
  std::vector<app::StoredSession> session;
  if (groups.size() >= 2 || (grid && !groups.empty())) {
    for (app::TemperatureGroup& g : groups) {
      session.push_back(
          {build_checked_dataset(std::move(g.parts), data),
           app::SessionTemperature{g.temperature_c, g.min_temperature_c, g.max_temperature_c}});
    }
    return session;
  }
  app::Dataset dataset =
      plain.empty() ? load_dataset(data) : build_checked_dataset(std::move(plain), data);
  std::optional<app::SessionTemperature> heading;
  if (grid && temperature_c) heading = {*temperature_c, *temperature_c, *temperature_c};
  session.push_back({std::move(dataset), heading});
  return session;
}

/// `stats SESSION.csv --cal tool.json`: the stored calibration on this session, held out.
void run_stored(const StatsOptions& o, app::ReportFormat format) {
  const auto use = parse_choice<app::StoredUse>(
      o.interpolation, "--interpolation",
      {{"linear", app::StoredUse::interpolate}, {"nearest", app::StoredUse::nearest}});
  const std::optional<double> temperature_c = parse_temperature_option(o.temperature);
  const app::CalibrationFile file = app::read_calibration_file(o.data.cal_file);
  naming_options(stats_settings, [&] { app::require_unit(file, o.data.cal_file, o.unit); });
  DataOptions data = o.data;
  data.cal_file.clear();
  const std::vector<app::StoredSession> session = stored_session(o, data, file, temperature_c);
  const std::optional<double> single_deg = parse_cal_inclination(o.data.cal_inclination);
  const app::StoredEvaluation evaluation = naming_options(stats_settings, [&] {
    return app::evaluate_stored(session, file, o.data.cal_file, use, single_deg,
                                o.data.set_tolerance_deg, temperature_c);
  });
  std::ostringstream text;
  naming_options(stats_settings, [&] { app::write_stored_report(text, evaluation, format); });
  if (!o.plot_dir.empty()) {
    if (evaluation.temperatures.empty()) {
      throw app::InputError("--plot", 0, "",
                            "with --cal tool.json only over temperature (a session of several "
                            "temperatures or a calibration with a temperature grid): "
                            "sigma_T_temperature.svg of the held-out figures");
    }
    const std::vector<app::TemperatureEvaluation> held_out =
        app::held_out_by_temperature(evaluation);
    naming_options(stats_settings, [&] {
      (void)app::write_sigma_t_temperature_plot(held_out, o.plot_dir, o.data.set_tolerance_deg);
    });
  }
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
  const app::ReportFormat format = parse_report_format(o.format);
  check_temperature_tolerance(o.temperature_tolerance_c);
  app::ReportOptions report;
  report.format = format;
  if (!o.data.cal_file.empty() && app::looks_like_calibration_file(o.data.cal_file)) {
    run_stored(o, format);
    return;
  }
  if (!o.temperature.empty()) {
    throw app::InputError("--temperature", 0, "",
                          "only with --cal tool.json of a calibration with a temperature grid");
  }
  if (!o.baseline.empty()) {
    report.baseline = app::parse_method(o.baseline);
    if (!report.baseline)
      throw app::InputError("--baseline", 0, "", "unknown method '" + o.baseline + "'");
  }
  const std::vector<app::Method> methods = parse_methods(o.methods);
  (void)parse_cal_inclination(o.data.cal_inclination);  // a bad option fails before any read
  std::vector<app::TurntableData> plain;
  std::vector<app::TemperatureGroup> groups =
      read_temperature_groups(o.data, o.temperature_tolerance_c, plain, "data");
  if (groups.size() >= 2) {
    // Several soak temperatures: each evaluated apart, the tables per temperature.
    const std::vector<app::TemperatureEvaluation> by_temperature =
        evaluate_by_temperature(o.data, methods, std::move(groups), load_tc_source(o.data));
    for (const app::TemperatureEvaluation& t : by_temperature)
      require_each_method_runs(t.evaluation);
    std::ostringstream text;
    naming_options(stats_settings, [&] {
      app::write_stats_report(text, by_temperature, report);
      if (!o.plot_dir.empty())
        app::write_plots(by_temperature, o.plot_dir, o.data.set_tolerance_deg);
    });
    app::standard_output() << text.str();
    return;
  }
  const app::Dataset dataset =
      plain.empty() ? load_dataset(o.data) : build_checked_dataset(std::move(plain), o.data);
  const app::Evaluation evaluation =
      evaluate_loaded(o.data, methods, dataset, load_tc_source(o.data));
  require_each_method_runs(evaluation);

  // Build the whole report before printing anything: bad input leaves stdout empty.
  std::ostringstream text;
  naming_options(stats_settings, [&] {
    app::write_stats_report(text, evaluation, report);
    if (!o.plot_dir.empty()) app::write_plots(evaluation, o.plot_dir);
  });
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
      "Files whose temperature_c column holds several soak temperatures: each temperature "
      "evaluated apart, the tables per temperature (degrees C) and inclination "
      "(--temperature-tolerance; docs/output.md).\n"
      "With --cal tool.json (a calibration file, `balcal calibrate -o`): that stored "
      "calibration evaluated on the session instead, held out, beside the file's in-sample "
      "figures; a calibration with a temperature grid at each position's temperature "
      "(docs/calibration-file.md).\n"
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
      "(the paper's Figs. 1, 2, 4) and bar charts comparing the methods (Figs. 3, 5); over "
      "several temperatures those per temperature and sigma_T_temperature.svg, sigma_T "
      "(degrees) against temperature (degrees C) per method. With --cal tool.json over "
      "temperature: sigma_T_temperature.svg of the held-out figures only");
  add_data_options(*cmd, options->data);
  cmd->add_option("--unit", options->unit,
                  "With --cal tool.json: the unit of the session's raw readings; must equal the "
                  "calibration file's")
      ->capture_default_str();
  cmd->add_option("--interpolation", options->interpolation,
                  "With --cal tool.json of several sets: 'linear' (the matrices interpolated in "
                  "inclination, as apply uses them) or 'nearest' (the nearest set's)")
      ->capture_default_str();
  add_temperature_tolerance_option(*cmd, options->temperature_tolerance_c,
                                   "evaluated and reported apart");
  cmd->add_option("--temperature", options->temperature,
                  "With --cal tool.json of a calibration with a temperature grid and a session "
                  "without a temperature_c column: the sensor temperature of every row, degrees C "
                  "(-60 to 300)");
  cmd->callback([options] { run_stats(*options); });
}

}  // namespace balcal::cli
