#include "common.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "input_error.hpp"
#include "turntable_csv.hpp"

namespace balcal::cli {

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
  cmd.add_option("--set-tolerance", options.set_tolerance_deg,
                 "Positions whose reference inclinations agree within this many degrees form one "
                 "inclination set (degrees)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--position-tolerance", options.position_tolerance_deg,
                 "A method's calibration position matches a data position when inclination and "
                 "toolface agree within this many degrees (degrees)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

std::string sample_data_path() {
  return (std::filesystem::path(BALCAL_DATA_DIR) / "sample_turntable.csv").string();
}

namespace {

/// Merges several files: positions at the same exact (I, T) are averaged over all their rows.
app::TurntableData merge(std::vector<app::TurntableData> parts) {
  if (parts.size() == 1) return std::move(parts.front());
  app::TurntableData out;
  std::map<std::pair<double, double>, std::size_t> index;
  for (app::TurntableData& part : parts) {
    out.source += (out.source.empty() ? "" : ", ") + part.source;
    out.row_count += part.row_count;
    for (std::string& c : part.comments) out.comments.push_back(std::move(c));
    for (const app::TurntablePosition& p : part.positions) {
      const auto [it, inserted] =
          index.try_emplace({p.inclination_deg, p.toolface_deg}, out.positions.size());
      if (inserted) {
        out.positions.push_back(p);
        continue;
      }
      app::TurntablePosition& q = out.positions[it->second];
      const int n = q.reading_count + p.reading_count;
      q.mean_reading = (q.mean_reading * q.reading_count + p.mean_reading * p.reading_count) / n;
      q.reading_count = n;
    }
  }
  return out;
}

app::Dataset read_all(const std::vector<std::string>& files, const DataOptions& options) {
  std::vector<app::TurntableData> parts;
  for (const std::string& f : files) parts.push_back(app::read_turntable_csv_file(f));
  app::DatasetOptions dataset_options;
  dataset_options.set_tolerance_deg = options.set_tolerance_deg;
  dataset_options.position_tolerance_deg = options.position_tolerance_deg;
  dataset_options.print_warnings = options.print_warnings;
  return app::build_dataset(merge(std::move(parts)), dataset_options);
}

}  // namespace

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
  double value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value) || value < 0 || value > 180) {
    throw app::InputError(
        "--cal-inclination", 0, "",
        "expected 'per-set' or an inclination in degrees (0 to 180), got '" + text + "'");
  }
  return value;
}

app::Evaluation load_and_evaluate(const DataOptions& options,
                                  const std::vector<app::Method>& methods) {
  app::EvaluationOptions eval;
  eval.methods = methods;
  eval.cal_inclination_deg = parse_cal_inclination(options.cal_inclination);
  eval.position_tolerance_deg = options.position_tolerance_deg;
  const app::Dataset dataset = load_dataset(options);
  const std::optional<app::Dataset> tc_source = load_tc_source(options);
  if (tc_source) eval.tc_source = &*tc_source;
  return app::evaluate(dataset, eval);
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
          "unknown method '" + name + "' (available: TC,BC,ABC,EABC,EABC-sector,LS)");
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
        "unknown method '" + name + "' (available: TC,BC,ABC,EABC,EABC-sector,LS)");
  }
  return *method;
}

namespace {

template <class Names>
std::string join_names(const Names& names) {
  std::string text;
  for (const auto& n : names) {
    if (!text.empty()) text += ", ";
    text += n;
  }
  return text;
}

}  // namespace

void add_isa_option(CLI::App& cmd, std::string& isa) {
  cmd.add_option("--isa", isa,
                 "Instruction set of the batch solver: auto (the widest this CPU runs) or one of " +
                     join_names(app::built_batch_solver_names()) +
                     ". The sets agree to about 1e-12 deg (the rounding of C*M near vertical); "
                     "only the last bits differ (sse2 has no FMA: the same bits on every x86-64 "
                     "CPU tested)")
      ->capture_default_str();
}

const app::BatchSolver& parse_isa(const std::string& name) {
  if (const app::BatchSolver* s = app::find_batch_solver(name)) return *s;
  std::vector<std::string_view> runnable;
  for (const app::BatchSolver* s : app::available_batch_solvers()) runnable.push_back(s->name);
  const auto built = app::built_batch_solver_names();
  const bool is_built = std::find(built.begin(), built.end(), name) != built.end();
  throw app::InputError(
      "--isa", 0, "",
      (is_built ? "this CPU cannot run '" + name + "'" : "unknown instruction set '" + name + "'") +
          " (it runs: auto, " + join_names(runnable) + ")");
}

app::CalibrationExport calibrate_method(const DataOptions& options, app::Method method) {
  const app::Evaluation evaluation = load_and_evaluate(options, {method});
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
