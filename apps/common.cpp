#include "common.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "balcal/temperature_table.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "io/turntable_csv.hpp"
#include "report/report.hpp"

namespace balcal::cli {

namespace {

/// The settings of app::DatasetOptions and the data set (app::build_dataset(), app::evaluate())
/// that their checks name.
constexpr std::array<SettingOption, 2> data_settings{
    {{"set_tolerance_deg", "--set-tolerance"}, {"position_tolerance_deg", "--position-tolerance"}}};

}  // namespace

void add_data_options(CLI::App& cmd, DataOptions& options) {
  add_tolerance_options(cmd, options);
  cmd.add_option("--cal-inclination", options.cal_inclination,
                 "'per-set': each set is calibrated from its own positions (the paper's "
                 "protocol); a number X (degrees): the set nearest X calibrates every set")
      ->capture_default_str();
  cmd.add_option("--cal", options.cal_file,
                 "Take TC's calibration positions (x-up I=90° T=0°, y-up I=90° T=90°, z-up I=0°) "
                 "from this CSV instead of the data files. stats: a calibration file "
                 "(`balcal calibrate -o tool.json`) instead evaluates that stored calibration");
}

void add_tolerance_options(CLI::App& cmd, DataOptions& options) {
  add_nonnegative_option(cmd, "--set-tolerance", options.set_tolerance_deg, "degrees",
                         "Positions whose reference inclinations agree within this many degrees "
                         "form one inclination set; z-up is every position within it of 0° "
                         "(degrees, >= 0)");
  add_nonnegative_option(cmd, "--position-tolerance", options.position_tolerance_deg, "degrees",
                         "A method's calibration position matches a data position when "
                         "inclination and toolface agree within this many degrees (degrees, >= 0)");
  cmd.add_flag("--strict", options.strict,
               "Treat the data's plausibility warnings (docs/csv.md) as errors: exit 2, no output");
}

CLI::Option* add_nonnegative_option(CLI::App& cmd, const std::string& name, double& target,
                                    const std::string& unit, const std::string& help) {
  return cmd
      .add_option_function<std::string>(
          name,
          [&target, name, unit](const std::string& text) {
            const std::optional<double> value = parse_option_number(text);
            if (!value || *value < 0) {
              throw app::InputError(
                  name, 0, "",
                  "expected a number of " + unit + " >= 0, got " + app::csv::quote(text));
            }
            target = *value;
          },
          help)
      ->type_name("NUMBER")
      ->default_str(fmt::format("{}", target));
}

std::optional<double> parse_option_number(std::string_view text) noexcept {
  double value = 0;
  if (text.starts_with('+') || app::csv::parse_number(text, value) != app::csv::NumberStatus::ok)
    return std::nullopt;
  return value;
}

std::optional<double> parse_inclination_option(std::string_view text) noexcept {
  const std::optional<double> value = parse_option_number(text);
  if (!value || *value < 0 || *value > 180) return std::nullopt;
  return value;
}

void refuse_choice(const std::string& text, const std::string& option,
                   const std::vector<std::string_view>& choices) {
  std::string message = "expected ";  // appends only: GCC 12's -Wrestrict misfires on "x" + s
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) message.append(i + 1 == choices.size() ? " or " : ", ");
    message.append("'").append(choices[i]).append("'");
  }
  message.append(", got '").append(text).append("'");
  throw app::InputError(option, 0, "", message);
}

app::InputError with_option_names(const app::InputError& error,
                                  std::span<const SettingOption> settings) {
  std::string file = error.file();
  std::string column = error.column();
  std::string message = error.message();
  for (const SettingOption& s : settings) {
    const std::string token = fmt::format("`{}`", s.setting);
    for (std::size_t at = message.find(token); at != std::string::npos;
         at = message.find(token, at + s.option.size()))
      message.replace(at, token.size(), s.option);
    if (error.line() == 0 && error.column().empty() && error.file() == s.setting) {
      file = s.file.empty() ? s.option : s.file;
      if (!s.file.empty()) column = s.option;
    }
  }
  return app::InputError(file, error.line(), column, message);
}

app::ReportFormat parse_report_format(const std::string& text) {
  return parse_choice<app::ReportFormat>(text, "--format",
                                         {{"text", app::ReportFormat::text},
                                          {"md", app::ReportFormat::md},
                                          {"csv", app::ReportFormat::csv},
                                          {"json", app::ReportFormat::json},
                                          {"markdown", app::ReportFormat::md}});
}

std::uint64_t parse_count(const std::string& text, const std::string& option, std::uint64_t max,
                          const std::string& unit) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || ptr != end || v > max) {
    throw app::InputError(option, 0, "",
                          fmt::format("expected a whole number of {} from 0 to {}, got {}", unit,
                                      max, app::csv::quote(text)));
  }
  return v;
}

std::string sample_data_path() {
  return (std::filesystem::path(BALCAL_DATA_DIR) / "sample_turntable.csv").string();
}

app::Dataset build_checked_dataset(std::vector<app::TurntableData> parts,
                                   const DataOptions& options) {
  app::DatasetOptions dataset_options;
  dataset_options.set_tolerance_deg = options.set_tolerance_deg;
  dataset_options.position_tolerance_deg = options.position_tolerance_deg;
  dataset_options.print_warnings = options.print_warnings;
  app::Dataset dataset = naming_options(
      data_settings, [&] { return app::build_dataset(std::move(parts), dataset_options); });
  if (options.strict && !dataset.warnings.empty()) {
    throw app::InputError(
        dataset.data.source, 0, "",
        fmt::format("--strict: {} plausibility warning{} (the first: {})", dataset.warnings.size(),
                    dataset.warnings.size() == 1 ? "" : "s", dataset.warnings.front()));
  }
  return dataset;
}

namespace {

app::Dataset read_all(const std::vector<std::string>& files, const DataOptions& options) {
  std::vector<app::TurntableData> parts;
  for (const std::string& f : files) parts.push_back(app::read_turntable_csv_file(f));
  return build_checked_dataset(std::move(parts), options);
}

}  // namespace

app::Evaluation evaluate_loaded(const DataOptions& options, const std::vector<app::Method>& methods,
                                const app::Dataset& dataset,
                                const std::optional<app::Dataset>& tc_source) {
  app::EvaluationOptions eval;
  eval.methods = methods;
  eval.cal_inclination_deg = parse_cal_inclination(options.cal_inclination);
  eval.position_tolerance_deg = options.position_tolerance_deg;
  if (tc_source) eval.tc_source = &*tc_source;
  return naming_options(data_settings, [&] { return app::evaluate(dataset, eval); });
}

app::Dataset load_dataset(const DataOptions& options) {
  return read_all(
      options.files.empty() ? std::vector<std::string>{sample_data_path()} : options.files,
      options);
}

std::optional<app::Dataset> load_tc_source(const DataOptions& options) {
  if (options.cal_file.empty()) return std::nullopt;
  return read_all({options.cal_file}, options);
}

std::optional<double> parse_cal_inclination(const std::string& text) {
  if (text == "per-set") return std::nullopt;
  const std::optional<double> value = parse_inclination_option(text);
  if (!value) {
    throw app::InputError(
        "--cal-inclination", 0, "",
        "expected 'per-set' or an inclination in degrees (0 to 180), got '" + text + "'");
  }
  return *value;
}

app::Evaluation load_and_evaluate(const DataOptions& options,
                                  const std::vector<app::Method>& methods) {
  (void)parse_cal_inclination(options.cal_inclination);  // a bad option fails before any read
  const app::Dataset dataset = load_dataset(options);
  const std::optional<app::Dataset> tc_source = load_tc_source(options);
  return evaluate_loaded(options, methods, dataset, tc_source);
}

std::optional<double> parse_temperature_option(const std::string& text) {
  if (text.empty()) return std::nullopt;
  double t = 0;
  if (std::string e = app::csv::temperature_error(text, t); !e.empty())
    throw app::InputError("--temperature", 0, "", e);
  return t;
}

int parse_temperature_fit(const std::string& text) {
  if (app::csv::equals_ignore_case(text, "linear")) return 0;
  for (int d = 1; d <= balcal::max_temperature_polynomial_degree; ++d) {
    if (app::csv::equals_ignore_case(text, "poly" + std::to_string(d))) return d;
  }
  throw app::InputError("--temperature-fit", 0, "",
                        "expected linear, poly1, poly2 or poly3, got '" + text + "'");
}

std::vector<app::TemperatureGroup> read_temperature_groups(const DataOptions& options,
                                                           double tolerance_c,
                                                           std::vector<app::TurntableData>& plain,
                                                           const std::string& label) {
  const std::vector<std::string> files =
      options.files.empty() ? std::vector<std::string>{sample_data_path()} : options.files;
  // Standard input can be read once only (InputFile refuses a second '-'): its text is kept, to
  // be read again without the split.
  std::optional<std::string> stdin_text;
  const auto read_stdin = [&]() {
    app::InputFile in("-");
    std::ostringstream text;
    text << in.stream().rdbuf();
    if (in.stream().bad()) throw std::runtime_error("stdin: read error");
    stdin_text = text.str();
  };
  const auto read = [&](const std::string& f, std::optional<double> split_temperature_c) {
    if (f != "-") return app::read_turntable_csv_file(f, split_temperature_c);
    std::istringstream text(*stdin_text);
    return app::read_turntable_csv(text, "stdin", split_temperature_c);
  };
  std::vector<app::TurntableData> parts;
  for (const std::string& f : files) {
    if (f == "-") read_stdin();
    parts.push_back(read(f, tolerance_c));
  }
  std::vector<app::TemperatureGroup> groups = app::group_by_temperature(parts, tolerance_c);
  if (groups.empty()) plain = std::move(parts);
  if (groups.size() == 1 && stdin_text) {  // one soak temperature: read as one data set
    for (const std::string& f : files) plain.push_back(read(f, std::nullopt));
  }
  if (groups.size() >= 2) {
    std::cerr << fmt::format(
        "balcal: note: {} of {} temperatures (positions grouped within {} °C): {}\n", label,
        groups.size(), app::format_shortest(tolerance_c), app::describe_temperature_grid(groups));
  }
  return groups;
}

std::vector<app::TemperatureEvaluation> evaluate_by_temperature(
    const DataOptions& options, const std::vector<app::Method>& methods,
    std::vector<app::TemperatureGroup> groups, const std::optional<app::Dataset>& tc_source) {
  std::vector<app::TemperatureEvaluation> evaluations;
  for (app::TemperatureGroup& g : groups) {
    const app::Dataset dataset = build_checked_dataset(std::move(g.parts), options);
    evaluations.push_back({g.temperature_c, g.min_temperature_c, g.max_temperature_c,
                           evaluate_loaded(options, methods, dataset, tc_source)});
  }
  return evaluations;
}

void add_temperature_tolerance_option(CLI::App& cmd, double& tolerance_c, const std::string& what) {
  add_nonnegative_option(cmd, "--temperature-tolerance", tolerance_c, "degrees C",
                         "With a temperature_c column: positions whose mean temperatures lie "
                         "more than this apart belong to different soak temperatures, " +
                             what + " (docs/calibration-file.md); degrees C, at least 0.1");
}

void check_temperature_tolerance(double tolerance_c) {
  if (tolerance_c < 0.1) {
    throw app::InputError("--temperature-tolerance", 0, "",
                          "at least 0.1 °C (the grid temperatures are rounded to 0.1 °C)");
  }
}

std::vector<app::Method> parse_methods(const std::string& text) {
  std::vector<app::Method> methods;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    const auto m = app::parse_method(name);
    if (!m) {
      throw app::InputError(
          "--methods", 0, "",
          "unknown method '" + name + "' (available: TC,BC,ABC,EABC,EABC-blend,EABC-mean,LS)");
    }
    if (std::find(methods.begin(), methods.end(), *m) == methods.end()) methods.push_back(*m);
  }
  if (methods.empty()) throw app::InputError("--methods", 0, "", "no method given");
  return methods;
}

app::Method parse_one_method(const std::string& name) {
  const auto method = app::parse_method(name);
  if (!method) {
    throw app::InputError(
        "--method", 0, "",
        "unknown method '" + name + "' (available: TC,BC,ABC,EABC,EABC-blend,EABC-mean,LS)");
  }
  return *method;
}

void add_isa_option(CLI::App& cmd, std::string& isa) {
  cmd.add_option("--isa", isa,
                 "Instruction set of the batch solver: auto (the widest this CPU runs) or one of " +
                     app::join_isa_names(app::built_isa_sets) +
                     ". The sets agree to about 1e-12 deg (the rounding of C*M near vertical); "
                     "only the last bits differ (sse2 has no FMA: the same bits on every x86-64 "
                     "CPU tested)")
      ->capture_default_str();
}

const app::BatchSolver& parse_isa(const std::string& name) {
  if (const app::BatchSolver* s = app::find_batch_solver(name)) return *s;
  throw app::InputError("--isa", 0, "", app::batch_solvers().refusal(name));
}

app::CalibrationExport calibrate_method(const DataOptions& options, app::Method method) {
  (void)parse_cal_inclination(options.cal_inclination);
  const app::Dataset dataset = load_dataset(options);
  return calibrate_method(options, method, dataset, load_tc_source(options));
}

app::CalibrationExport calibrate_method(const DataOptions& options, app::Method method,
                                        const app::Dataset& dataset,
                                        const std::optional<app::Dataset>& tc_source) {
  if (method == app::Method::TC && dataset.sets.empty()) {
    // TC needs only x-up, y-up and z-up: a file of those alone calibrates it (one correction,
    // listed at I = 0°, TC's calibration inclination).
    const app::Dataset& source = tc_source ? *tc_source : dataset;
    app::CalibrationExport calibration;
    calibration.method = method;
    calibration.source = dataset.data.source;
    calibration.entries.push_back({0.0, 0.0, app::calibrate_tc_positions(source)});
    calibration.warnings = dataset.warnings;
    if (tc_source)
      for (const std::string& w : tc_source->warnings) calibration.warnings.push_back(w);
    return calibration;
  }
  const app::Evaluation evaluation = evaluate_loaded(options, {method}, dataset, tc_source);
  app::CalibrationExport calibration = app::make_calibration_export(evaluation, method);
  if (calibration.entries.empty()) {
    std::string reason =
        calibration.skipped.empty() ? "no set" : calibration.skipped.front().reason;
    throw app::InputError(evaluation.source, 0, "",
                          std::string(app::method_name(method)) + " cannot calibrate: " + reason);
  }
  return calibration;
}

}  // namespace balcal::cli
