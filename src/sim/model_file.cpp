/// \file model_file.cpp
/// The simulator's model files (model_file.hpp): parameters, validation, text form and parser.

#include "sim/model_file.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <istream>
#include <set>
#include <sstream>
#include <type_traits>
#include <variant>

#include <fmt/format.h>

#include "io/csv_fields.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"

namespace balcal::app {

// --- Parameters ----------------------------------------------------------------------------------

namespace {

using ValueRef = std::variant<double*, int*, bool*, std::uint64_t*, std::vector<double>*>;

struct Parameter {
  ParameterInfo info;
  std::function<ValueRef(SimulationConfig&)> ref;
  double min = -1e300;  ///< accepted range of a number or of each list element
  double max = 1e300;
};

/// The group of the temperature keys: written into a CSV header only when the plan has
/// temperatures (files without keep their bytes), optional in a header read back.
constexpr std::string_view temperature_group = "Temperature";

constexpr std::array<char, 3> axis_names{'x', 'y', 'z'};

std::vector<Parameter> build_parameters() {
  std::vector<Parameter> p;
  std::string group;
  const auto add = [&p, &group](std::string key, std::string unit, std::string help,
                                std::function<ValueRef(SimulationConfig&)> ref, double min,
                                double max) {
    p.push_back(
        {{std::move(key), std::move(unit), std::move(help), group}, std::move(ref), min, max});
  };
  // Families of keys: one per axis, the key and help patterns formatted with the axis name ({0}:
  // x, y, z), or one per ordered pair of different axes ({0}{1}: xy, xz, yx, ...), in that order.
  using AxisField = std::function<double*(SimulationConfig&, int)>;
  using PairField = std::function<double*(SimulationConfig&, int, int)>;
  const auto add_per_axis = [&add](std::string_view key, const std::string& unit,
                                   std::string_view help, const AxisField& field, double min,
                                   double max) {
    for (int i = 0; i < 3; ++i) {
      const char a = axis_names[static_cast<std::size_t>(i)];
      add(
          fmt::format(fmt::runtime(key), a), unit, fmt::format(fmt::runtime(help), a),
          [field, i](SimulationConfig& c) -> ValueRef { return field(c, i); }, min, max);
    }
  };
  const auto add_per_pair = [&add](std::string_view key, const std::string& unit,
                                   std::string_view help, const PairField& field, double min,
                                   double max) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i == j) continue;
        const char a = axis_names[static_cast<std::size_t>(i)];
        const char b = axis_names[static_cast<std::size_t>(j)];
        add(
            fmt::format(fmt::runtime(key), a, b), unit, fmt::format(fmt::runtime(help), a, b),
            [field, i, j](SimulationConfig& c) -> ValueRef { return field(c, i, j); }, min, max);
      }
    }
  };
  group = "Run";
  add(
      "seed", "", "seed of the random generator (splitmix64-seeded xoshiro256**), 0 to 2^64-1",
      [](SimulationConfig& c) -> ValueRef { return &c.seed; }, 0, 0);

  group = "Accelerometer";
  add(
      "sensitivity_v_per_g", "V/g", "nominal sensitivity of the analogue output",
      [](SimulationConfig& c) -> ValueRef { return &c.model.sensitivity_v_per_g; }, 1e-9, 1e9);
  add_per_axis(
      "scale_error_{0}_ppm", "ppm", "scale-factor error of the {0} axis",
      [](SimulationConfig& c, int i) { return &c.model.scale_error_ppm[i]; }, -1e5, 1e5);
  add_per_axis(
      "bias_{0}_mg", "mg", "bias of the {0} axis, 5 mV per mg at 5 V/g",
      [](SimulationConfig& c, int i) { return &c.model.bias_mg[i]; }, -1000, 1000);
  add_per_pair(
      "misalignment_{0}{1}_mrad", "mrad", "tilt of the {0} sensitive axis towards case axis {1}",
      [](SimulationConfig& c, int i, int j) { return &c.model.misalignment_mrad[i][j]; }, -100,
      100);
  add_per_axis(
      "quadratic_{0}_ug_per_g2", "ug/g^2",
      "quadratic nonlinearity K2 of the {0} axis: adds K2*a{0}^2",
      [](SimulationConfig& c, int i) { return &c.model.quadratic_ug_per_g2[i]; }, -1e5, 1e5);
  add_per_pair(
      "cross_axis_{0}{1}_ug_per_g2", "ug/g^2",
      "cross-axis nonlinearity of the {0} axis: adds K*a{0}*a{1}",
      [](SimulationConfig& c, int i, int j) { return &c.model.cross_axis_ug_per_g2[i][j]; }, -1e5,
      1e5);
  add(
      "noise_uv_rms", "uV",
      "white noise of every reading of every axis, rms at the analogue output",
      [](SimulationConfig& c) -> ValueRef { return &c.model.noise_uv_rms; }, 0, 1e6);
  add(
      "output_decimals", "", "decimal places of the recorded volts (paper: 5); -1: no rounding",
      [](SimulationConfig& c) -> ValueRef { return &c.model.output_decimals; }, -1, 12);

  group = "Turntable";
  add(
      "encoder_resolution_deg", "deg",
      "turntable encoder resolution, both axes: the table reaches the nearest multiple; 0: "
      "continuous",
      [](SimulationConfig& c) -> ValueRef { return &c.model.encoder_resolution_deg; }, 0, 10);
  add(
      "inclination_positioning_noise_deg", "deg",
      "random positioning error (sigma) of the inclination axis",
      [](SimulationConfig& c) -> ValueRef { return &c.model.inclination_positioning_noise_deg; }, 0,
      10);
  add(
      "toolface_positioning_noise_deg", "deg",
      "random positioning error (sigma) of the toolface axis",
      [](SimulationConfig& c) -> ValueRef { return &c.model.toolface_positioning_noise_deg; }, 0,
      10);
  add(
      "axis_play_deg", "deg",
      "random tilt (sigma per component) of the toolface axis in its bearings at each position",
      [](SimulationConfig& c) -> ValueRef { return &c.model.axis_play_deg; }, 0, 10);
  add(
      "base_tilt_inclination_deg", "deg",
      "tilt of the turntable base from level that adds to the inclination",
      [](SimulationConfig& c) -> ValueRef { return &c.model.base_tilt_inclination_deg; }, -10, 10);
  add(
      "base_tilt_cross_deg", "deg",
      "tilt of the turntable base across the inclination plane (turns T by ~atan(tilt/sin I) near "
      "vertical)",
      [](SimulationConfig& c) -> ValueRef { return &c.model.base_tilt_cross_deg; }, -10, 10);
  add(
      "wobble_deg", "deg", "amplitude of the wobble (tilt) of the toolface axis",
      [](SimulationConfig& c) -> ValueRef { return &c.model.wobble_deg; }, -10, 10);
  add(
      "wobble_harmonic", "",
      "times the wobble turns per revolution of the toolface axis (-100 to 100)",
      [](SimulationConfig& c) -> ValueRef { return &c.model.wobble_harmonic; }, -100, 100);
  add(
      "wobble_phase_deg", "deg", "phase of the wobble at toolface 0",
      [](SimulationConfig& c) -> ValueRef { return &c.model.wobble_phase_deg; }, -1e6, 1e6);

  group = "Plan";
  add(
      "sets_deg", "deg", "inclinations of the test sets, comma-separated, each 0 to 180",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.set_inclinations_deg; }, 0, 180);
  add(
      "toolface_start_deg", "deg", "first toolface of every set's sweep",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.toolface_start_deg; }, -3600, 3600);
  add(
      "toolface_stop_deg", "deg", "last toolface of the sweep (inclusive)",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.toolface_stop_deg; }, -3600, 3600);
  add(
      "toolface_step_deg", "deg", "toolface step of the sweep",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.toolface_step_deg; }, 1e-6, 3600);
  add(
      "tc_positions", "",
      "also record TC's x-up (90,0), y-up (90,90), z-up (0,0) positions first: true/false",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.tc_positions; }, 0, 0);
  add(
      "readings_per_position", "", "consecutive readings recorded at each position (paper: 4)",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.readings_per_position; }, 1, 10000);

  group = std::string(temperature_group);
  add(
      "temperatures_c", "degC",
      "sensor temperatures of the sessions, comma-separated, -60 to 300: the whole plan once per "
      "temperature, with a temperature_c column; empty: no temperature column",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.temperatures_c; },
      csv::min_temperature_c, csv::max_temperature_c);
  add(
      "temperature_rate_c_per_position", "degC",
      "change of the sensor temperature per position within a session (negative: cooling "
      "sweep); 0: soaked",
      [](SimulationConfig& c) -> ValueRef { return &c.plan.temperature_rate_c_per_position; }, -10,
      10);
  add(
      "temperature_lag_positions", "positions",
      "time constant of the recorded temperature behind the sensor's (first-order lag); 0: none",
      [](SimulationConfig& c) -> ValueRef { return &c.model.temperature_lag_positions; }, 0, 1e6);
  add(
      "reference_temperature_c", "degC",
      "temperature at which scale errors, biases and misalignments hold as given",
      [](SimulationConfig& c) -> ValueRef { return &c.model.reference_temperature_c; },
      csv::min_temperature_c, csv::max_temperature_c);
  constexpr std::array<const char*, 3> per{"C", "C^2", "C^3"};
  for (int k = 0; k < 3; ++k) {
    add_per_axis(
        fmt::format("scale_tc{}_{{0}}_ppm", k + 1), fmt::format("ppm/deg{}", per[k]),
        fmt::format("scale-factor temperature coefficient of order {} of the {{0}} axis", k + 1),
        [k](SimulationConfig& c, int i) { return &c.model.scale_tc_ppm[k][i]; }, -1e4, 1e4);
  }
  for (int k = 0; k < 3; ++k) {
    add_per_axis(
        fmt::format("bias_tc{}_{{0}}_ug", k + 1), fmt::format("ug/deg{}", per[k]),
        fmt::format("bias temperature coefficient of order {} of the {{0}} axis", k + 1),
        [k](SimulationConfig& c, int i) { return &c.model.bias_tc_ug[k][i]; }, -1e4, 1e4);
  }
  add_per_pair(
      "misalignment_tc_{0}{1}_urad_per_c", "urad/degC",
      "drift of the {0} axis's tilt towards case axis {1} with temperature",
      [](SimulationConfig& c, int i, int j) { return &c.model.misalignment_tc_urad_per_c[i][j]; },
      -1e4, 1e4);
  return p;
}

const std::vector<Parameter>& parameters() {
  static const std::vector<Parameter> p = build_parameters();
  return p;
}

const Parameter* find_parameter(std::string_view key) {
  for (const Parameter& p : parameters()) {
    if (p.info.key == key) return &p;
  }
  return nullptr;
}

std::string format_double(double v) { return fmt::format("{}", v); }

/// Parses a finite double; returns an error message or "".
std::string parse_double(std::string_view text, double& out) {
  std::string_view t = csv::trim_line(text);
  if (t.empty()) return "missing value";
  double v = 0;
  if (csv::parse_number(t, v) != csv::NumberStatus::ok)
    return fmt::format("{} is not a finite number", csv::quote(t));
  out = v;
  return "";
}

std::string check_range(const Parameter& p, double v) {
  if (v < p.min || v > p.max) {
    return fmt::format("{} is out of range [{}, {}]", format_double(v), format_double(p.min),
                       format_double(p.max));
  }
  return "";
}

/// Sets the parameter; returns an error message or "".
std::string assign(const Parameter& p, SimulationConfig& config, std::string_view text) {
  const std::string_view t = csv::trim_line(text);
  return std::visit(
      [&](auto* target) -> std::string {
        using T = std::remove_pointer_t<decltype(target)>;
        if constexpr (std::is_same_v<T, double>) {
          double v = 0;
          if (std::string e = parse_double(t, v); !e.empty()) return e;
          if (std::string e = check_range(p, v); !e.empty()) return e;
          *target = v;
        } else if constexpr (std::is_same_v<T, int>) {
          if (t.empty()) return "missing value";
          int v = 0;
          std::string_view digits = t;
          if (digits.front() == '+') digits.remove_prefix(1);
          const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
          if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
            return fmt::format("{} is not an integer", csv::quote(t));
          }
          if (std::string e = check_range(p, v); !e.empty()) return e;
          *target = v;
        } else if constexpr (std::is_same_v<T, bool>) {
          std::string lower(t);
          std::transform(lower.begin(), lower.end(), lower.begin(),
                         [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
          if (lower == "true" || lower == "yes" || lower == "on" || lower == "1") {
            *target = true;
          } else if (lower == "false" || lower == "no" || lower == "off" || lower == "0") {
            *target = false;
          } else {
            return fmt::format("{} is not true or false", csv::quote(t));
          }
        } else if constexpr (std::is_same_v<T, std::uint64_t>) {
          if (t.empty()) return "missing value";
          std::uint64_t v = 0;
          const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
          if (ec != std::errc() || end != t.data() + t.size()) {
            return fmt::format("{} is not an integer from 0 to 18446744073709551615",
                               csv::quote(t));
          }
          *target = v;
        } else {
          // Comma-separated, at least one number: an empty list would make a file of TC
          // positions only, which has nothing to evaluate.
          std::vector<double> values;
          if (t.empty() && p.info.group == temperature_group) {  // no temperatures
            *target = std::move(values);
            return "";
          }
          if (t.empty())
            return fmt::format("empty list: give at least one value ({})", p.info.unit);
          {
            std::string_view rest = t;
            while (true) {
              const std::size_t cut = rest.find(',');
              double v = 0;
              if (std::string e = parse_double(rest.substr(0, cut), v); !e.empty()) return e;
              if (std::string e = check_range(p, v); !e.empty()) return e;
              values.push_back(v);
              if (cut == std::string_view::npos) break;
              rest = rest.substr(cut + 1);
            }
          }
          *target = std::move(values);
        }
        return "";
      },
      p.ref(config));
}

}  // namespace

const std::vector<ParameterInfo>& model_parameters() {
  static const std::vector<ParameterInfo> infos = [] {
    std::vector<ParameterInfo> v;
    for (const Parameter& p : parameters()) v.push_back(p.info);
    return v;
  }();
  return infos;
}

std::string parameter_value(const SimulationConfig& config, std::string_view key) {
  const Parameter* p = find_parameter(key);
  if (p == nullptr) return "";
  SimulationConfig copy = config;
  return std::visit(
      [](auto* value) -> std::string {
        using T = std::remove_pointer_t<decltype(value)>;
        if constexpr (std::is_same_v<T, double>) {
          return format_double(*value);
        } else if constexpr (std::is_same_v<T, bool>) {
          return *value ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          std::string s;
          for (const double v : *value) s += (s.empty() ? "" : ", ") + format_double(v);
          return s;
        } else {
          return fmt::format("{}", *value);
        }
      },
      p->ref(copy));
}

std::string try_set_parameter(SimulationConfig& config, std::string_view key,
                              std::string_view text) {
  const Parameter* p = find_parameter(key);
  if (p == nullptr) return "unknown key (docs/simulator.md lists the keys)";
  return assign(*p, config, text);
}

void set_parameter(SimulationConfig& config, std::string_view key, std::string_view text,
                   const std::string& source, long line) {
  if (std::string e = try_set_parameter(config, key, text); !e.empty()) {
    throw InputError(source, line, csv::escape(key), e);
  }
}

void validate(const SimulationConfig& config, const std::string& source) {
  const SimulationPlan& plan = config.plan;
  if (!(plan.toolface_stop_deg >= plan.toolface_start_deg)) {
    throw InputError(
        source, 0, "toolface_stop_deg",
        fmt::format("stop {} is before start {}", format_double(plan.toolface_stop_deg),
                    format_double(plan.toolface_start_deg)));
  }
  const long toolfaces = toolface_count(plan);
  const double rows =
      (static_cast<double>(toolfaces) * static_cast<double>(plan.set_inclinations_deg.size()) +
       (plan.tc_positions ? 3.0 : 0.0)) *
      plan.readings_per_position;
  if (rows < 1)
    throw InputError(source, 0, "sets_deg",
                     "the plan has no positions (no sets and no TC positions)");
  if (rows > 1e7) {
    throw InputError(source, 0, "toolface_step_deg",
                     fmt::format("the plan would write {} rows (at most 10000000)", rows));
  }
  if (!plan.temperatures_c.empty()) {
    const double span =
        plan.temperature_rate_c_per_position * (rows / plan.readings_per_position - 1);
    for (const double t : plan.temperatures_c) {
      if (!(t + span >= -60 && t + span <= 300)) {
        throw InputError(
            source, 0, "temperature_rate_c_per_position",
            fmt::format("the session at {} degC would end at {} degC (at most -60 to 300)",
                        format_double(t), format_double(t + span)));
      }
    }
    if (rows * static_cast<double>(plan.temperatures_c.size()) > 1e7) {
      throw InputError(source, 0, "temperatures_c",
                       fmt::format("the plan would write {} rows (at most 10000000)",
                                   rows * static_cast<double>(plan.temperatures_c.size())));
    }
  }
  SimulationConfig copy = config;  // the accessors take a mutable config; nothing is changed
  for (const Parameter& p : parameters()) {  // values set directly in the struct, not parsed
    const std::string bad = std::visit(
        [&p](auto* value) -> std::string {
          using T = std::remove_pointer_t<decltype(value)>;
          if constexpr (std::is_same_v<T, double> || std::is_same_v<T, int>) {
            const auto v = static_cast<double>(*value);
            if (!std::isfinite(v)) return "not a finite number";
            return check_range(p, v);
          } else if constexpr (std::is_same_v<T, std::vector<double>>) {
            for (const double v : *value) {
              if (!std::isfinite(v)) return "not a finite number";
              if (std::string e = check_range(p, v); !e.empty()) return e;
            }
            return "";
          } else {
            return "";
          }
        },
        p.ref(copy));
    if (!bad.empty()) throw InputError(source, 0, std::string(p.info.key), bad);
  }
}

std::string format_model(const SimulationConfig& config, std::string_view prefix) {
  std::string out;
  const bool temperatures = !config.plan.temperatures_c.empty();
  for (const Parameter& p : parameters()) {
    if (!temperatures && p.info.group == temperature_group) continue;
    out += fmt::format("{}{} = {}\n", prefix, p.info.key, parameter_value(config, p.info.key));
  }
  return out;
}

namespace {

/// Line 1 without a UTF-8 byte-order mark, accepted in model files as in CSV files.
std::string_view without_bom(std::string_view line) {
  return line.starts_with(csv::bom) ? csv::trim_line(line.substr(csv::bom.size())) : line;
}

/// Parses one "key = value" line (already stripped of any comment prefix).
void parse_model_line(SimulationConfig& config, std::string_view text, const std::string& source,
                      long line, std::set<std::string, std::less<>>& seen) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos) {
    throw InputError(
        source, line, "",
        fmt::format("expected 'key = value', got {}", csv::quote(csv::trim_line(text))));
  }
  const std::string key(csv::trim_line(text.substr(0, eq)));
  if (key.empty()) throw InputError(source, line, "", "missing key before '='");
  if (!seen.insert(key).second) throw InputError(source, line, csv::escape(key), "key given twice");
  set_parameter(config, key, text.substr(eq + 1), source, line);
}

}  // namespace

SimulationConfig read_model_text(std::istream& in, const std::string& source,
                                 const SimulationConfig& base) {
  SimulationConfig config = base;
  std::set<std::string, std::less<>> seen;
  std::string raw;
  long line = 0;
  while (std::getline(in, raw)) {
    ++line;
    std::string_view t = csv::trim_line(raw);
    if (line == 1) t = without_bom(t);
    if (t.empty() || t.front() == '#') continue;
    parse_model_line(config, t, source, line, seen);
  }
  validate(config, source);
  return config;
}

SimulationConfig read_model_file(const std::string& path, const SimulationConfig& base) {
  InputFile in(path);
  return read_model_text(in.stream(), in.name(), base);
}

SimulationConfig read_model_from_csv_header(std::istream& csv, const std::string& source) {
  SimulationConfig config;
  std::set<std::string, std::less<>> seen;
  std::string raw;
  long line = 0;
  while (std::getline(csv, raw)) {
    ++line;
    std::string_view t = csv::trim_line(raw);
    if (line == 1) t = without_bom(t);
    if (t.empty()) continue;
    if (t.front() != '#') break;  // the header row: the comment header is over
    t.remove_prefix(1);
    if (t.find('=') == std::string_view::npos) continue;  // prose
    parse_model_line(config, csv::trim_line(t), source, line, seen);
  }
  for (const Parameter& p : parameters()) {
    if (!seen.contains(p.info.key) && p.info.group != temperature_group) {
      throw InputError(source, 0, std::string(p.info.key),
                       "missing from the comment header: not a file written by balcal simulate?");
    }
  }
  validate(config, source);
  return config;
}

}  // namespace balcal::app
