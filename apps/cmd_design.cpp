// `balcal design`: which calibration design gives the smallest attitude errors for this sensor
// and this turntable — the analytic prediction and a Monte Carlo side by side (docs/design.md).

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "common.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "io/shortest_text.hpp"
#include "report/design_plot.hpp"
#include "report/design_report.hpp"
#include "sim/model_file.hpp"

namespace balcal::cli {

namespace {

// --- Option parsing ----------------------------------------------------------------------------

/// `text` cut at every `separator` into items trimmed of spaces and tabs (one empty item for an
/// empty text).
std::vector<std::string_view> split_option_items(std::string_view text, char separator) {
  std::vector<std::string_view> items;
  while (true) {
    const std::size_t cut = text.find(separator);
    items.push_back(app::csv::trim(text.substr(0, cut)));
    if (cut == std::string_view::npos) break;
    text.remove_prefix(cut + 1);
  }
  return items;
}

/// `text`, trimmed, as a number of `option` (parse_option_number()). Throws InputError
/// "OPTION: 'TEXT' is not a number".
double require_option_number(std::string_view text, const std::string& option) {
  const std::string_view trimmed = app::csv::trim(text);
  const std::optional<double> value = parse_option_number(trimmed);
  if (!value)
    throw app::InputError(option, 0, "", "'" + std::string(trimmed) + "' is not a number");
  return *value;
}

/// `v` rounded to 1e-9 (degrees or °C): "1:2:0.1" gives 1.2, not 1.2000000000000002.
double round_nano(double v) { return std::round(v * 1e9) / 1e9 + 0.0; }

/// A list of numbers of `option` (--inclinations, --temperature-grids): comma-separated items,
/// each a number or an inclusive range START:STOP:STEP ("0.5:5:0.5" = 0.5, 1, …, 5;
/// "0.612,1.206,2:5:1"), each value rounded to 1e-9. Throws InputError on bad syntax, a
/// non-positive step or more than 1000 values; range checks are app::validate_study()'s.
std::vector<double> parse_number_list(const std::string& text, const std::string& option) {
  constexpr std::size_t max_values = 1000;
  std::vector<double> out;
  for (const std::string_view item : split_option_items(text, ',')) {
    if (item.empty()) throw app::InputError(option, 0, "", "empty item in '" + text + "'");
    const std::vector<std::string_view> range = split_option_items(item, ':');
    if (range.size() == 1) {
      out.push_back(round_nano(require_option_number(item, option)));
    } else if (range.size() == 3) {
      const double start = require_option_number(range[0], option);
      const double stop = require_option_number(range[1], option);
      const double step = require_option_number(range[2], option);
      if (!(step > 0)) {
        throw app::InputError(option, 0, "",
                              "the step of '" + std::string(item) + "' must be positive");
      }
      if (stop < start)
        throw app::InputError(option, 0, "", "'" + std::string(item) + "': STOP is below START");
      const double count = std::floor((stop - start) / step + 1e-9) + 1;
      if (count > static_cast<double>(max_values)) {
        throw app::InputError(option, 0, "",
                              fmt::format("'{}' gives more than {} values", item, max_values));
      }
      for (long k = 0; k < static_cast<long>(count); ++k)
        out.push_back(round_nano(start + static_cast<double>(k) * step));
    } else {
      throw app::InputError(option, 0, "",
                            "'" + std::string(item) + "' is neither a number nor START:STOP:STEP");
    }
    if (out.size() > max_values)
      throw app::InputError(option, 0, "", fmt::format("more than {} values", max_values));
  }
  return out;
}

/// --temperature-range LOW:HIGH, °C, each rounded to 1e-9. Range checks are
/// app::validate_temperature_study()'s.
std::pair<double, double> parse_temperature_range(const std::string& text) {
  const std::vector<std::string_view> parts = split_option_items(text, ':');
  if (parts.size() != 2) {
    throw app::InputError("--temperature-range", 0, "",
                          "expected LOW:HIGH in degC, got '" + text + "'");
  }
  return {round_nano(require_option_number(parts[0], "--temperature-range")),
          round_nano(require_option_number(parts[1], "--temperature-range"))};
}

/// --temperature-grids: calibration temperature counts as parse_number_list() reads them ("2,3,4",
/// "2:8:1"), each a whole number from 2 to app::max_temperature_grid_count; sorted ascending,
/// each once.
std::vector<int> parse_temperature_grid_counts(const std::string& text) {
  std::vector<int> out;
  for (const double v : parse_number_list(text, "--temperature-grids")) {
    if (!(v >= 2 && v <= app::max_temperature_grid_count) || v != std::floor(v)) {
      throw app::InputError("--temperature-grids", 0, "",
                            fmt::format("'{}': each count must be a whole number from 2 to {}",
                                        app::format_shortest(v), app::max_temperature_grid_count));
    }
    out.push_back(static_cast<int>(v));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

/// --ic: comma-separated items, each "per-set" (nullopt) or a calibration inclination in degrees
/// (rounded to 1e-9).
std::vector<std::optional<double>> parse_calibration_protocols(const std::string& text) {
  std::vector<std::optional<double>> out;
  for (const std::string_view item : split_option_items(text, ',')) {
    if (item == "per-set") {
      out.emplace_back(std::nullopt);
    } else if (item.empty()) {
      throw app::InputError("--ic", 0, "", "empty item in '" + text + "'");
    } else if (const std::optional<double> ic = parse_option_number(item)) {
      out.emplace_back(round_nano(*ic));
    } else {
      throw app::InputError("--ic", 0, "",
                            "expected 'per-set' or a calibration inclination in degrees, got '" +
                                std::string(item) + "'");
    }
  }
  return out;
}

/// The option of each setting of app::StudyConfig and app::TemperatureStudyConfig that the
/// study's checks name.
constexpr std::array<SettingOption, 9> design_settings{{
    {"methods", "--methods"},
    {"calibration_inclinations_deg", "--ic"},
    {"set_inclinations_deg", "--inclinations"},
    {"trials", "--trials"},
    {"low_c:high_c", "--temperature-range"},
    {"single_c", "--single-temperature"},
    {"grid_counts", "--temperature-grids"},
    {"step_c", "--temperature-step"},
    {"tolerance", "--temperature-tolerance"},
}};

struct DesignOptions {
  std::string methods = "TC,BC,ABC,EABC,EABC-blend,EABC-mean,LS";
  std::string ic = "per-set";
  std::string inclinations;  ///< empty: the model's sets_deg
  std::string model_file;
  std::string trials = "2000";
  std::string threads = "0";
  std::string isa = "auto";
  std::string seed;  ///< empty: the model's seed
  std::string normals = "ziggurat";
  std::string trig = "polynomial";
  std::string format = "text";
  std::string plot;
  bool timing = false;
  std::string temperature_range;   ///< empty: no temperature study
  std::string single_temperature;  ///< empty: the model's reference_temperature_c
  std::string temperature_grids = "2,3,4,5,6";
  std::string temperature_step = "2.5";
  std::string temperature_tolerance = "10";
  std::string temperature_plot;
  std::string temperature_fit = "linear";
};

/// The temperature study's options, or nullopt without --temperature-range (the other
/// --temperature-* options then are refused: they would do nothing). Checks the
/// --temperature-plot target too.
std::optional<app::TemperatureStudyConfig> temperature_options(const DesignOptions& o,
                                                               bool others_given) {
  if (o.temperature_range.empty()) {
    if (others_given) {
      throw app::InputError("--temperature-range", 0, "",
                            "--single-temperature, --temperature-grids, --temperature-step, "
                            "--temperature-tolerance, --temperature-fit and --temperature-plot "
                            "need --temperature-range LOW:HIGH");
    }
    return std::nullopt;
  }
  app::TemperatureStudyConfig t;
  std::tie(t.low_c, t.high_c) = parse_temperature_range(o.temperature_range);
  if (!o.single_temperature.empty())
    t.single_c = require_option_number(o.single_temperature, "--single-temperature");
  t.grid_counts = parse_temperature_grid_counts(o.temperature_grids);
  t.step_c = require_option_number(o.temperature_step, "--temperature-step");
  t.tolerance = require_option_number(o.temperature_tolerance, "--temperature-tolerance") / 100;
  t.polynomial_degree = parse_temperature_fit(o.temperature_fit);
  naming_options(design_settings, [&] { app::validate_temperature_study(t); });
  if (!o.temperature_plot.empty()) {
    app::check_output_target(o.temperature_plot);
    if (o.temperature_plot == o.plot)
      throw app::InputError("--temperature-plot", 0, "", "the same file as --plot");
  }
  return t;
}

void run_design(const DesignOptions& o, bool temperature_options_given) {
  const app::ReportFormat format = parse_report_format(o.format);

  app::SimulationConfig model;  // defaults: default_sensor_model(), the paper's plan, sample_seed
  std::string source = "default model (docs/simulator.md)";
  if (!o.model_file.empty()) {
    model = app::read_model_file(o.model_file, model);
    source = o.model_file == "-" ? "stdin" : o.model_file;
  }
  if (!o.plot.empty()) app::check_output_target(o.plot);  // before the Monte Carlo runs
  const std::optional<app::TemperatureStudyConfig> temperature =
      temperature_options(o, temperature_options_given);

  app::StudyConfig config;
  config.model = model.model;
  config.plan = model.plan;
  config.seed = o.seed.empty() ? model.seed
                               : parse_count(o.seed, "--seed",
                                             std::numeric_limits<std::uint64_t>::max(), "seeds");
  config.methods = parse_methods(o.methods);
  config.calibration_inclinations_deg = parse_calibration_protocols(o.ic);
  if (!o.inclinations.empty())
    config.plan.set_inclinations_deg = parse_number_list(o.inclinations, "--inclinations");
  config.normals = parse_choice<app::NormalMethod>(
      o.normals, "--normals",
      {{"polar", app::NormalMethod::polar}, {"ziggurat", app::NormalMethod::ziggurat}});
  config.trig = parse_choice<app::TrigMethod>(
      o.trig, "--trig",
      {{"polynomial", app::TrigMethod::polynomial}, {"libm", app::TrigMethod::libm}});
  config.trials = parse_count(o.trials, "--trials", app::max_monte_carlo_trials, "trials");
  config.threads = static_cast<unsigned>(parse_count(o.threads, "--threads", 1024, "threads"));
  config.solver = &parse_isa(o.isa);
  config.progress = true;  // drawn only when stderr is a terminal and the run takes > 1 s

  // Without --inclinations the sets are the model file's sets_deg, and named so.
  std::array<SettingOption, design_settings.size()> settings = design_settings;
  if (o.inclinations.empty() && !o.model_file.empty()) {
    for (SettingOption& s : settings) {
      if (s.setting == "set_inclinations_deg") s = {s.setting, "sets_deg", source};
    }
  }
  const app::DesignStudy study =
      naming_options(settings, [&] { return app::run_design_study(config, source, temperature); });

  // Everything is built before anything is printed: bad input leaves stdout empty.
  std::ostringstream text;
  app::write_design_report(text, study, format);
  if (!o.plot.empty()) app::write_design_plot(study, o.plot);
  if (!o.temperature_plot.empty()) app::write_temperature_plot(study, o.temperature_plot);
  app::standard_output() << text.str();
  if (o.timing && study.monte_carlo) {
    const app::MonteCarloResult& r = *study.monte_carlo;
    std::cerr << fmt::format(
        "balcal design: {} trials in {:.3f} s on {} threads ({} batch solver): {:.0f} trials/s\n",
        r.trials, r.seconds, r.threads, r.isa, r.trials_per_second());
  }
}

}  // namespace

void add_design_command(CLI::App& app) {
  auto options = std::make_shared<DesignOptions>();
  CLI::App* cmd = app.add_subcommand(
      "design",
      "Predicts the attitude errors each calibration design will give on this sensor and turntable "
      "(the error model of balcal simulate, docs/simulator.md) before any turntable time is spent: "
      "per calibration protocol, method and inclination, the toolface σ_T, the expected dT p-p, "
      "σ_I "
      "and the mean errors, degrees — the exact first-order prediction "
      "(include/balcal/error_model.hpp) "
      "and a seeded Monte Carlo of simulate -> calibrate -> evaluate side by side, with each "
      "design's "
      "triplet determinants and condition numbers (docs/design.md). The Monte Carlo result is the "
      "same "
      "for any --threads.\n"
      "Examples:\n"
      "  balcal design --inclinations 0.5:5:0.5 --trials 5000 --plot sigma_T.svg\n"
      "  balcal design --model docs/design-study/wobble.txt --methods "
      "ABC,EABC,EABC-blend,EABC-mean,LS --ic "
      "per-set,1.206\n"
      "  balcal design --trials 0 --format json        (the prediction only, instantly)");
  cmd->add_option("--methods", options->methods,
                  "Comma-separated methods: TC, BC, ABC, EABC, EABC-blend, EABC-mean, LS")
      ->capture_default_str();
  cmd->add_option(
         "--ic", options->ic,
         "Calibration inclination(s), comma-separated: 'per-set' (Ic = each evaluated inclination, "
         "the "
         "calibration positions taken from its sweep: the paper's protocol) or Ic in degrees (one "
         "calibration at Ic for every set, from a sweep at Ic)")
      ->capture_default_str();
  cmd->add_option(
         "--inclinations", options->inclinations,
         "Evaluated inclinations, degrees: comma-separated numbers and/or START:STOP:STEP ranges "
         "(both ends included), e.g. 0.5:5:0.5. Default: the model's sets_deg (the paper's 5.004, "
         "3.006, 1.998, 1.206, 0.612)")
      ->type_name("LIST");
  cmd->add_option(
         "--model", options->model_file,
         "Error model file of balcal simulate ('key = value' lines, docs/simulator.md; "
         "balcal simulate --print-model writes one). Its sweep (toolface_start/stop/step_deg), "
         "readings_per_position and seed are used too. Default: the default model")
      ->type_name("FILE");
  cmd->add_option("--trials", options->trials,
                  "Monte Carlo trials (turntable sessions); 0: the prediction only")
      ->type_name("N")
      ->capture_default_str();
  cmd->add_option("--threads", options->threads,
                  "Worker threads; 0: every core. The result does not depend on it")
      ->type_name("N")
      ->capture_default_str();
  add_isa_option(*cmd, options->isa);
  cmd->add_option("--seed", options->seed,
                  "Seed of the Monte Carlo (default: the model's seed, 20240607)")
      ->type_name("N");
  cmd->add_option("--normals", options->normals,
                  "Normal deviates of the Monte Carlo's simulator: ziggurat (fast) or polar (as "
                  "balcal simulate: each trial is then balcal simulate --seed <its seed>); the "
                  "same distribution, other numbers")
      ->capture_default_str();
  cmd->add_option("--trig", options->trig,
                  "Sines and cosines of the Monte Carlo's turntable geometry: polynomial (fast; "
                  "within 2 ulp) or libm (as balcal simulate; with --normals polar each trial "
                  "is then balcal simulate --seed <its seed>)")
      ->capture_default_str();
  cmd->add_option("--format", options->format,
                  "Output format: text, md, csv or json (docs/design.md)")
      ->capture_default_str();
  cmd->add_option(
         "--plot", options->plot,
         "Also write an SVG of σ_T against inclination, one line per method (prediction) with the "
         "Monte Carlo markers")
      ->type_name("FILE.svg");
  cmd->add_flag("--timing", options->timing,
                "Print the Monte Carlo's wall time and trials/s on stderr");
  cmd->add_option(
         "--temperature-range", options->temperature_range,
         "Also answer 'what do I lose without temperature compensation, and how many calibration "
         "temperatures do I need' over LOW:HIGH, °C (e.g. 25:150), for the model's temperature "
         "coefficients (docs/simulator.md): per method and inclination the worst σ_T (°) and "
         "noise-free dT p-p (°) of a tool calibrated at --single-temperature only and of tables "
         "of --temperature-grids equally spaced calibration temperatures, and the fewest "
         "temperatures within --temperature-tolerance of the isothermal σ_T "
         "(docs/temperature.md). With --format csv the report is this table's rows")
      ->type_name("LOW:HIGH");
  const auto* single = cmd->add_option("--single-temperature", options->single_temperature,
                                       "The uncompensated tool's one calibration temperature, "
                                       "°C (default: the model's reference_temperature_c, 25)")
                           ->type_name("C");
  const auto* grids =
      cmd->add_option("--temperature-grids", options->temperature_grids,
                      "Calibration temperature counts of the tables, 2 to 12: numbers and "
                      "START:STOP:STEP ranges, e.g. 2:8:1; each table equally spaced over the "
                      "range, ends included")
          ->type_name("LIST")
          ->capture_default_str();
  const auto* step = cmd->add_option("--temperature-step", options->temperature_step,
                                     "Evaluation step over the range, °C (each table's "
                                     "midpoints are evaluated too)")
                         ->type_name("C")
                         ->capture_default_str();
  const auto* tolerance =
      cmd->add_option("--temperature-tolerance", options->temperature_tolerance,
                      "'temps needed': the fewest calibration temperatures whose σ_T is at most "
                      "(1 + PCT/100)× the isothermal σ_T at every evaluated temperature, percent")
          ->type_name("PCT")
          ->capture_default_str();
  const auto* temperature_plot =
      cmd->add_option("--temperature-plot", options->temperature_plot,
                      "Also write an SVG of σ_T (°) against the sensor temperature (°C): the "
                      "first --methods method at the smallest --inclinations, first protocol; "
                      "the isothermal tool, the single temperature and every table")
          ->type_name("FILE.svg");
  const auto* fit =
      cmd->add_option("--temperature-fit", options->temperature_fit,
                      "The tables' fit in temperature: linear (piecewise, exact at each "
                      "calibration temperature) or poly1, poly2, poly3 (every matrix element a "
                      "least-squares polynomial over the table's temperatures; a table of n <= D "
                      "temperatures takes degree n - 1), as `calibrate --temperature-fit`")
          ->capture_default_str();
  cmd->callback([options, single, grids, step, tolerance, temperature_plot, fit] {
    const std::size_t given = single->count() + grids->count() + step->count() +
                              tolerance->count() + temperature_plot->count() + fit->count();
    run_design(*options, given > 0);
  });
}

}  // namespace balcal::cli
