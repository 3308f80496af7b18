#pragma once
/// \file evaluate.hpp
/// Runs correction methods on the inclination sets of a Dataset: calibrate from the method's
/// positions, correct every position of the set, and collect the paper's error statistics.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "balcal/correction.hpp"
#include "balcal/design.hpp"
#include "balcal/stats.hpp"
#include "io/dataset.hpp"

namespace balcal::app {

/// The methods the app offers (docs/methods.md).
enum class Method { TC, BC, ABC, EABC, EABC_blend, EABC_mean, LS };

/// "TC", "BC", "ABC", "EABC", "EABC-blend", "EABC-mean", "LS".
[[nodiscard]] std::string_view method_name(Method m) noexcept;
/// Parses a method name (case-insensitive); nullopt when unknown.
[[nodiscard]] std::optional<Method> parse_method(std::string_view name) noexcept;
/// All methods, in the order above.
[[nodiscard]] const std::vector<Method>& all_methods();

/// The design of `m` at calibration inclination `ic_deg` (ignored by TC).
[[nodiscard]] balcal::Design<double> method_design(Method m, double ic_deg) noexcept;

/// Why calibrate() (or linearize_design()) failed, for people: the status, the 1-based group or
/// position, and the failing figure. An infinite condition number reads "singular (infinite
/// condition number)": a message never prints inf or nan.
[[nodiscard]] std::string describe_calibration_failure(balcal::CalibrationStatus status, int group,
                                                       int position, double figure);

struct EvaluationOptions {
  std::vector<Method> methods{Method::TC, Method::ABC, Method::EABC};
  /// nullopt: each set is calibrated from its own positions (the paper's protocol, "per-set");
  /// a value X: the set nearest X calibrates every set.
  std::optional<double> cal_inclination_deg;
  double position_tolerance_deg = 0.01;
  /// TC's calibration positions from another file (--cal FILE); nullptr: from the dataset.
  const Dataset* tc_source = nullptr;
};

/// Error of one corrected position, degrees.
struct PointError {
  double inclination_ref_deg = 0;
  double toolface_ref_deg = 0;
  double inclination_error_deg = 0;  ///< dI = I_solved − I_ref
  double toolface_error_deg = 0;  ///< dT wrapped into (−180°, 180°]; 0 when !toolface_defined
  bool toolface_defined = false;
  int sector = -1;  ///< sector and blend rules: the group (sector) of this position
};

/// One method on one set.
struct MethodSetResult {
  Method method = Method::TC;
  int set_index = 0;
  double set_inclination_deg = 0;
  bool available = false;
  std::string unavailable_reason;  ///< why not, when !available (names the missing position)
  double calibration_inclination_deg = 0;  ///< inclination of the set that calibrated (TC: 0)
  balcal::ErrorStats<double> stats;
  std::vector<PointError> points;  ///< the set's positions, in toolface order
  std::optional<balcal::Correction<double>> correction;
};

/// Every method on every set.
struct Evaluation {
  std::string source;  ///< input file name(s), for reports
  std::vector<double> set_inclinations_deg;
  std::vector<Method> methods;
  std::vector<MethodSetResult> results;  ///< method-major: results[m * sets + s]
  /// The data's plausibility warnings (Dataset::warnings, then those of the TC source), carried
  /// into every report format (docs/output.md).
  std::vector<std::string> warnings;

  [[nodiscard]] const MethodSetResult& at(std::size_t method_index, std::size_t set_index) const {
    return results[method_index * set_inclinations_deg.size() + set_index];
  }
};

/// The evaluation of one soak temperature's positions (a TemperatureGroup, temperature_groups.hpp):
/// `balcal stats` reports per temperature, `balcal calibrate` files each temperature's sets.
struct TemperatureEvaluation {
  double temperature_c = 0;      ///< the group's temperature, °C (its rows' mean, to 0.1 °C)
  double min_temperature_c = 0;  ///< the coldest row of the group, °C
  double max_temperature_c = 0;  ///< the hottest row of the group, °C
  Evaluation evaluation;
};

/// Runs every method of `options` on every set of `dataset`. A method that cannot run on a set
/// (missing positions, singular design) is recorded as unavailable with the reason; the others
/// still run. Throws InputError only when the dataset has no inclination set.
[[nodiscard]] Evaluation evaluate(const Dataset& dataset, const EvaluationOptions& options);

/// TC's correction from the x-up, y-up and z-up positions of `dataset` alone (TC needs no
/// inclination set). Throws InputError naming the missing positions or why it failed.
[[nodiscard]] balcal::Correction<double> calibrate_tc_positions(const Dataset& dataset);

}  // namespace balcal::app
