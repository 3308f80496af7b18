#pragma once
/// \file common.hpp
/// Options and input loading shared by `balcal stats` and `balcal calibrate`.

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "calibration/calibration_export.hpp"
#include "io/csv_fields.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/temperature_groups.hpp"
#include "isa/batch_solver.hpp"
#include "report/report.hpp"
#include "study/evaluate.hpp"

namespace balcal::cli {

/// Options every data-reading command takes.
struct DataOptions {
  std::vector<std::string> files;
  double set_tolerance_deg = 0.05;
  double position_tolerance_deg = 0.01;
  std::string cal_inclination = "per-set";  ///< "per-set" or a number, degrees
  std::string cal_file;                     ///< TC positions from this file; empty: from the data
  bool print_warnings = true;               ///< the data set's warnings on stderr
  bool strict = false;  ///< --strict: a plausibility warning is an InputError (exit 2)
};

/// Registers --set-tolerance, --position-tolerance, --cal-inclination and --cal on `cmd`.
void add_data_options(CLI::App& cmd, DataOptions& options);

/// Registers only --set-tolerance and --position-tolerance (degrees) and --strict, as
/// add_data_options does.
void add_tolerance_options(CLI::App& cmd, DataOptions& options);

/// Registers option `name` taking a finite number >= 0 in `unit` (plural, e.g. "degrees") into
/// `target` (its current value is the default shown). Anything else throws InputError while
/// parsing: "NAME: expected a number of UNIT >= 0, got 'TEXT'".
CLI::Option* add_nonnegative_option(CLI::App& cmd, const std::string& name, double& target,
                                    const std::string& unit, const std::string& help);

/// --temperature as a number of °C (docs/csv.md's range); nullopt when not given. Throws
/// InputError naming the option.
[[nodiscard]] std::optional<double> parse_temperature_option(const std::string& text);

/// --temperature-fit: 0 for "linear" (piecewise linear in temperature), D for "polyD", the
/// least-squares polynomial of degree D = 1 to 3 (balcal::TemperatureTable::use_polynomial).
/// Throws InputError naming the option.
[[nodiscard]] int parse_temperature_fit(const std::string& text);

/// The whole of `text` as a finite number: app::csv::parse_number() (the app's one number
/// parser), without the leading '+' it takes in a CSV field; nullopt when it is not one.
[[nodiscard]] std::optional<double> parse_option_number(std::string_view text) noexcept;

/// The whole of `text` as an inclination in degrees, 0 to 180 (parse_option_number()); nullopt
/// when it is not one.
[[nodiscard]] std::optional<double> parse_inclination_option(std::string_view text) noexcept;

/// Throws InputError "OPTION: expected 'A' or 'B', got 'TEXT'" (the names of `choices` in their
/// order; "'A', 'B' or 'C'" for three).
[[noreturn]] void refuse_choice(const std::string& text, const std::string& option,
                                const std::vector<std::string_view>& choices);

/// The value of option `option` that `text` names among `choices` (names compared ignoring
/// case), e.g.
/// parse_choice<Scalar>(text, "--scalar", {{"double", Scalar::f64}, {"float", Scalar::f32}});
/// else InputError (refuse_choice(), naming each value by its first name: a later name of the
/// same value is an alias, accepted and not listed).
template <class T>
[[nodiscard]] T parse_choice(const std::string& text, const std::string& option,
                             std::initializer_list<std::pair<std::string_view, T>> choices) {
  std::vector<std::string_view> names;
  for (auto c = choices.begin(); c != choices.end(); ++c) {
    if (app::csv::equals_ignore_case(text, c->first)) return c->second;
    if (std::none_of(choices.begin(), c, [&](const auto& e) { return e.second == c->second; }))
      names.push_back(c->first);
  }
  refuse_choice(text, option, names);
}

/// --format of `balcal stats` and `balcal design`: text, md (or markdown), csv or json. Throws
/// InputError (parse_choice()).
[[nodiscard]] app::ReportFormat parse_report_format(const std::string& text);

/// A setting of one of src/'s plain option structs or functions, as its checks name it (e.g.
/// "trials"), and the option of the command that gives it. With a `file`, the setting came from
/// that file instead, as its key `option` (e.g. a model file's sets_deg).
struct SettingOption {
  std::string_view setting;
  std::string_view option;
  std::string_view file = {};
};

/// `error` with its settings named as the command's options: every "`SETTING`" of `settings` in
/// its message becomes the option's name (src/'s messages write a setting so: input_error.hpp),
/// and a file() that is a setting, with no line or column, becomes the option — or, for a setting
/// from a file, that file, with the key as the column.
[[nodiscard]] app::InputError with_option_names(const app::InputError& error,
                                                std::span<const SettingOption> settings);

/// `run()`; an InputError it throws is thrown again with_option_names(). An error about a file
/// `run` reads, named exactly as a setting and without a line, would be renamed too.
template <class Run>
auto naming_options(std::span<const SettingOption> settings, Run run) -> decltype(run()) {
  try {
    return run();
  } catch (const app::InputError& e) {
    throw with_option_names(e, settings);
  }
}

/// `text` as a whole number from 0 to `max`; else InputError "OPTION: expected a whole number of
/// UNIT from 0 to MAX, got 'TEXT'" (`unit` plural, e.g. "threads").
[[nodiscard]] std::uint64_t parse_count(const std::string& text, const std::string& option,
                                        std::uint64_t max, const std::string& unit);

/// The bundled sample, data/sample_turntable.csv.
[[nodiscard]] std::string sample_data_path();

/// Reads and merges `options.files` (positions at the same exact (I, T) in several files are
/// averaged together) into one dataset. Throws InputError.
[[nodiscard]] app::Dataset load_dataset(const DataOptions& options);

/// build_dataset() of `parts` with the options' tolerances and warnings; with --strict a
/// plausibility warning throws InputError.
[[nodiscard]] app::Dataset build_checked_dataset(std::vector<app::TurntableData> parts,
                                                 const DataOptions& options);

/// The TC source dataset of --cal, if given.
[[nodiscard]] std::optional<app::Dataset> load_tc_source(const DataOptions& options);

/// The --cal-inclination value: nullopt for "per-set". Throws InputError when it is neither.
[[nodiscard]] std::optional<double> parse_cal_inclination(const std::string& text);

/// Loads the data of `options` (and --cal's TC source) and runs `methods` on every set with the
/// calibration protocol of --cal-inclination. Throws InputError.
[[nodiscard]] app::Evaluation load_and_evaluate(const DataOptions& options,
                                                const std::vector<app::Method>& methods);

/// Runs `methods` on `dataset` (TC's positions from `tc_source` when given) with the
/// calibration protocol of --cal-inclination and the position tolerance of `options`.
[[nodiscard]] app::Evaluation evaluate_loaded(const DataOptions& options,
                                              const std::vector<app::Method>& methods,
                                              const app::Dataset& dataset,
                                              const std::optional<app::Dataset>& tc_source);

/// The turntable files of `options` read apart by temperature (read_turntable_csv's
/// split_temperature_c) and grouped by soak temperature within `tolerance_c`, °C
/// (group_by_temperature(), docs/calibration-file.md "Calibration over temperature"); with two
/// or more groups they are named on stderr ("balcal: note: LABEL of 2 temperatures (positions
/// grouped within 5 °C): 25 °C (rows 25 to 25 °C), ...", `label` e.g. "temperature grid"). Empty
/// when no file has a temperature_c column — the files as read are then left in `plain` (they
/// read the same without the split), for build_checked_dataset(). With one group the caller
/// reads the files again without the split, except standard input ("-", read once: its text is
/// kept and its data with one group left in `plain`, read without the split, as every file).
/// Throws InputError.
[[nodiscard]] std::vector<app::TemperatureGroup> read_temperature_groups(
    const DataOptions& options, double tolerance_c, std::vector<app::TurntableData>& plain,
    const std::string& label);

/// Each group of `groups` as a data set of its own (build_checked_dataset()) with `methods` run on
/// every set of it (evaluate_loaded()), in the groups' order. Throws InputError.
[[nodiscard]] std::vector<app::TemperatureEvaluation> evaluate_by_temperature(
    const DataOptions& options, const std::vector<app::Method>& methods,
    std::vector<app::TemperatureGroup> groups, const std::optional<app::Dataset>& tc_source);

/// Registers --temperature-tolerance (°C, default app::default_temperature_tolerance_c) on `cmd`;
/// `what` says what the command does with the groups; check_temperature_tolerance() checks it.
void add_temperature_tolerance_option(CLI::App& cmd, double& tolerance_c, const std::string& what);

/// Throws InputError unless `tolerance_c` ≥ 0.1 °C (the grid temperatures are rounded to 0.1 °C).
void check_temperature_tolerance(double tolerance_c);

/// Parses a comma-separated method list ("TC,ABC,EABC"). Throws InputError on an unknown name.
[[nodiscard]] std::vector<app::Method> parse_methods(const std::string& text);

/// Parses one method name. Throws InputError ("--method: unknown method ...") when unknown.
[[nodiscard]] app::Method parse_one_method(const std::string& name);

/// The corrections of `method` as `balcal calibrate` computes them: load_and_evaluate() and
/// make_calibration_export(). Throws InputError ("<source>: M cannot calibrate: <reason>") when
/// the method calibrates no set.
[[nodiscard]] app::CalibrationExport calibrate_method(const DataOptions& options,
                                                      app::Method method);
/// calibrate_method() on data already loaded (`dataset`, and --cal's `tc_source`).
[[nodiscard]] app::CalibrationExport calibrate_method(const DataOptions& options,
                                                      app::Method method,
                                                      const app::Dataset& dataset,
                                                      const std::optional<app::Dataset>& tc_source);

/// Registers --isa (default "auto") on `cmd`: the batch solver's instruction set.
void add_isa_option(CLI::App& cmd, std::string& isa);

/// The batch solver --isa names: "auto" (the widest this CPU runs) or a set's name. Throws
/// InputError ("--isa: ...") when the name is unknown or this CPU cannot run that set.
[[nodiscard]] const app::BatchSolver& parse_isa(const std::string& name);

}  // namespace balcal::cli
