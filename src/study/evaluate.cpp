#include "study/evaluate.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "balcal/attitude.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"

namespace balcal::app {

namespace {

constexpr std::array<std::pair<Method, std::string_view>, 7> method_names{{
    {Method::TC, "TC"},
    {Method::BC, "BC"},
    {Method::ABC, "ABC"},
    {Method::EABC, "EABC"},
    {Method::EABC_blend, "EABC-blend"},
    {Method::EABC_mean, "EABC-mean"},
    {Method::LS, "LS"},
}};

/// A calibration attempt: the correction, or why there is none.
struct Calibration {
  std::optional<balcal::Correction<double>> correction;
  std::string failure;
  double calibration_inclination_deg = 0;
};

/// Human-readable reason for a failed calibrate().
std::string describe_failure(const balcal::CalibrationResult<double>& r) {
  return describe_calibration_failure(r.status, r.group, r.position, r.figure);
}

/// Calibrates `design` after replacing its nominal positions with the matched data positions'
/// reference values: W is built from what the turntable reported, S from the mean readings.
Calibration calibrate_from(balcal::Design<double> design, const TurntableData& data,
                           const std::vector<int>& matched) {
  std::array<balcal::Vector3<double>, balcal::max_design_positions> readings;
  for (int i = 0; i < design.position_count; ++i) {
    const TurntablePosition& p =
        data.positions[static_cast<std::size_t>(matched[static_cast<std::size_t>(i)])];
    design.positions[static_cast<std::size_t>(i)] = {p.inclination_deg, p.toolface_deg};
    readings[static_cast<std::size_t>(i)] = p.mean_reading;
  }
  const auto result = balcal::calibrate<double>(
      design, std::span<const balcal::Vector3<double>>(
                  readings.data(), static_cast<std::size_t>(design.position_count)));
  Calibration c;
  if (result.ok()) {
    c.correction = result.correction;
  } else {
    c.failure = describe_failure(result);
  }
  return c;
}

/// TC from the x-up, y-up and z-up positions of `source`.
Calibration calibrate_tc(const Dataset& source) {
  Calibration c;
  const TcPositions& tc = source.tc;
  std::vector<std::string> missing;
  if (!tc.x_up) missing.emplace_back("x-up (I = 90°, T = 0°)");
  if (!tc.y_up) missing.emplace_back("y-up (I = 90°, T = 90°)");
  if (tc.z_up.empty()) missing.emplace_back("z-up (I = 0°)");
  if (!missing.empty()) {
    c.failure = "missing calibration position " + fmt::format("{}", fmt::join(missing, ", ")) +
                " in " + source.data.source;
    return c;
  }
  TurntableData merged;
  merged.positions.push_back(source.data.positions[static_cast<std::size_t>(*tc.x_up)]);
  merged.positions.push_back(source.data.positions[static_cast<std::size_t>(*tc.y_up)]);
  // Several z-up positions (their toolface is meaningless at I = 0) give one merged reading; W
  // uses the first one's reference attitude.
  TurntablePosition z = source.data.positions[static_cast<std::size_t>(tc.z_up.front())];
  z.mean_reading = *mean_z_up_reading(source);
  merged.positions.push_back(z);
  return calibrate_from(balcal::tc_design<double>(), merged, {0, 1, 2});
}

/// A balance or LS method calibrated from `set`'s positions at the design's toolfaces.
Calibration calibrate_in_set(Method method, const Dataset& dataset, const InclinationSet& set,
                             double tolerance_deg) {
  const balcal::Design<double> design = method_design(method, set.inclination_deg);
  std::vector<int> matched;
  for (const auto& p : design.position_span()) {
    const std::optional<int> found = find_in_set(dataset, set, p.toolface_deg, tolerance_deg);
    if (!found) {
      Calibration c;
      c.failure = fmt::format(
          "no calibration position at T = {:g}° (within {:g}°) in the set at I = {:.3f}°",
          p.toolface_deg, tolerance_deg, set.inclination_deg);
      return c;
    }
    matched.push_back(*found);
  }
  Calibration c = calibrate_from(design, dataset.data, matched);
  c.calibration_inclination_deg = set.inclination_deg;
  return c;
}

/// Corrects every position of `set` and collects the errors.
void evaluate_set(const Dataset& dataset, const InclinationSet& set,
                  const balcal::Correction<double>& correction, MethodSetResult& out) {
  balcal::ErrorAccumulator<double> errors;
  for (const int index : set.positions) {
    const TurntablePosition& p = dataset.data.positions[static_cast<std::size_t>(index)];
    const balcal::AttitudeDeg<double> solved =
        balcal::solve_attitude_deg<double>(correction.apply(p.mean_reading));
    errors.add(p.inclination_deg, p.toolface_deg, solved);
    PointError e;
    e.inclination_ref_deg = p.inclination_deg;
    e.toolface_ref_deg = p.toolface_deg;
    e.inclination_error_deg = solved.inclination_valid()
                                  ? solved.inclination_deg - p.inclination_deg
                                  : std::numeric_limits<double>::quiet_NaN();
    e.toolface_defined = solved.toolface_valid() && p.inclination_deg > 0;
    e.toolface_error_deg =
        e.toolface_defined ? balcal::toolface_error_deg(solved.toolface_deg, p.toolface_deg) : 0.0;
    e.sector = correction.sector_of(p.mean_reading);
    out.points.push_back(e);
  }
  out.stats = errors.result();
}

}  // namespace

std::string_view method_name(Method m) noexcept {
  for (const auto& [method, name] : method_names) {
    if (method == m) return name;
  }
  return "unknown";
}

std::optional<Method> parse_method(std::string_view name) noexcept {
  for (const auto& [method, n] : method_names) {
    if (csv::equals_ignore_case(n, name)) return method;
  }
  return std::nullopt;
}

const std::vector<Method>& all_methods() {
  static const std::vector<Method> methods = [] {
    std::vector<Method> v;
    for (const auto& entry : method_names) v.push_back(entry.first);
    return v;
  }();
  return methods;
}

balcal::Design<double> method_design(Method m, double ic_deg) noexcept {
  switch (m) {
    case Method::TC: return balcal::tc_design<double>();
    case Method::BC: return balcal::bc_design(ic_deg);
    case Method::ABC: return balcal::abc_design(ic_deg);
    case Method::EABC: return balcal::eabc_design(ic_deg);
    case Method::EABC_blend: return balcal::eabc_blend_design(ic_deg);
    case Method::EABC_mean: return balcal::eabc_mean_design(ic_deg);
    case Method::LS: return balcal::ls_design(ic_deg);
  }
  return {};
}

Evaluation evaluate(const Dataset& dataset, const EvaluationOptions& options) {
  if (dataset.sets.empty()) {
    throw InputError(
        dataset.data.source, 0, "",
        fmt::format(
            "no inclination set to evaluate (the file holds only calibration positions: "
            "z-up, every position within the set tolerance of {}° of I = 0°, and x-up, "
            "y-up at I = 90°, T = 0° and 90°; a smaller `set_tolerance_deg` keeps low sets)",
            dataset.set_tolerance_deg));
  }
  Evaluation ev;
  ev.source = dataset.data.source;
  ev.warnings = dataset.warnings;
  if (options.tc_source != nullptr && options.tc_source != &dataset) {
    for (const std::string& w : options.tc_source->warnings) ev.warnings.push_back(w);
  }
  ev.methods = options.methods;
  for (const InclinationSet& set : dataset.sets)
    ev.set_inclinations_deg.push_back(set.inclination_deg);

  // With a fixed calibration inclination, the set nearest to it calibrates every set.
  std::optional<std::size_t> fixed_cal_set;
  if (options.cal_inclination_deg) {
    const double x = *options.cal_inclination_deg;
    const auto nearest =
        std::min_element(dataset.sets.begin(), dataset.sets.end(),
                         [x](const InclinationSet& a, const InclinationSet& b) {
                           return std::abs(a.inclination_deg - x) < std::abs(b.inclination_deg - x);
                         });
    fixed_cal_set = static_cast<std::size_t>(nearest - dataset.sets.begin());
  }

  for (const Method method : options.methods) {
    std::optional<Calibration> shared;  // TC, or any method with a fixed calibration set
    if (method == Method::TC) {
      shared = calibrate_tc(options.tc_source != nullptr ? *options.tc_source : dataset);
    } else if (fixed_cal_set) {
      shared = calibrate_in_set(method, dataset, dataset.sets[*fixed_cal_set],
                                options.position_tolerance_deg);
    }
    for (std::size_t s = 0; s < dataset.sets.size(); ++s) {
      const InclinationSet& set = dataset.sets[s];
      MethodSetResult r;
      r.method = method;
      r.set_index = static_cast<int>(s);
      r.set_inclination_deg = set.inclination_deg;
      const Calibration cal =
          shared ? *shared : calibrate_in_set(method, dataset, set, options.position_tolerance_deg);
      r.calibration_inclination_deg = cal.calibration_inclination_deg;
      if (cal.correction) {
        r.available = true;
        r.correction = cal.correction;
        evaluate_set(dataset, set, *cal.correction, r);
      } else {
        r.unavailable_reason = cal.failure;
      }
      ev.results.push_back(std::move(r));
    }
  }
  return ev;
}

balcal::Correction<double> calibrate_tc_positions(const Dataset& dataset) {
  const Calibration c = calibrate_tc(dataset);
  if (!c.correction)
    throw InputError(dataset.data.source, 0, "", "TC cannot calibrate: " + c.failure);
  return *c.correction;
}

std::string describe_calibration_failure(balcal::CalibrationStatus status, int group, int position,
                                         double figure) {
  std::string s = balcal::to_string(status);
  if (group >= 0) s += fmt::format(" (group {})", group + 1);
  if (position >= 0) s += fmt::format(" (position {})", position + 1);
  switch (status) {
    case balcal::CalibrationStatus::singular_group:
      s += fmt::format(": relative determinant {:.3g}", figure);
      break;
    case balcal::CalibrationStatus::ill_conditioned_group:
      s += std::isfinite(figure) ? fmt::format(": condition number {:.3g}", figure)
                                 : std::string(": singular (infinite condition number)");
      break;
    default: break;
  }
  return s;
}
}  // namespace balcal::app
