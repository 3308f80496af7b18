/// \file report.cpp
/// `balcal stats` reports: text, markdown, CSV and JSON (docs/output.md).

#include "report/report.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cctype>
#include <cmath>
#include <limits>
#include <ostream>

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "io/shortest_text.hpp"
#include "io/temperature_groups.hpp"
#include "report/text_table.hpp"

namespace balcal::app {

namespace {

/// Text and markdown decimals of the figures (the paper's tables; the set inclination's:
/// inclination_text()).
constexpr int figure_decimals = 5;
constexpr int percent_decimals = 1;

void render(std::ostream& out, const TextTable& t, ReportFormat format) {
  if (format == ReportFormat::md) {
    write_markdown_table(out, t);
  } else {
    write_text_table(out, t);
  }
}

bool same(double a, double b) noexcept {
  return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b));
}

/// "n = 73", "n = 71–73", or "" when no result is available.
std::string point_count_text(const Evaluation& e, std::size_t m) {
  int lo = 0;
  int hi = 0;
  bool any = false;
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    if (!r.available) continue;
    const int n = r.stats.toolface_error_deg.count;
    lo = any ? std::min(lo, n) : n;
    hi = any ? std::max(hi, n) : n;
    any = true;
  }
  if (!any) return "";
  return lo == hi ? fmt::format("n = {}", lo) : fmt::format("n = {}–{}", lo, hi);
}

/// How a non-TC method was calibrated, or "" (TC, nothing available).
std::string calibration_note(const Evaluation& e, std::size_t m) {
  if (e.methods[m] == Method::TC) return "";
  bool any = false;
  bool per_set = true;
  bool fixed = true;
  double first = 0;
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    if (!r.available) continue;
    if (!any) first = r.calibration_inclination_deg;
    any = true;
    per_set = per_set && same(r.calibration_inclination_deg, r.set_inclination_deg);
    fixed = fixed && same(r.calibration_inclination_deg, first);
  }
  if (!any) return "";
  if (per_set && e.set_inclinations_deg.size() > 1) {
    return "Calibrated per set: Ic = the set's inclination.";
  }
  if (fixed) return fmt::format("Calibrated at Ic = {}° for every set.", inclination_text(first));
  return "Calibration inclination differs between sets (see the JSON report).";
}

TextTable method_table(const Evaluation& e, std::size_t m, std::optional<double> temperature_c) {
  TextTable t;
  const std::string n = point_count_text(e, m);
  t.title = fmt::format("Table: {}{} — attitude errors, degrees{}", method_name(e.methods[m]),
                        at_temperature(temperature_c), n.empty() ? std::string() : " (" + n + ")");
  t.header.push_back("I (°)");
  for (Figure f : all_figures) t.header.push_back(fmt::format("{} (°)", figure_label(f)));
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    TextTable::Row row;
    row.cells.push_back(inclination_text(e.set_inclinations_deg[s]));
    if (!r.available) {
      row.span = "unavailable: " +
                 one_line(r.unavailable_reason.empty() ? "no reason given" : r.unavailable_reason);
    } else {
      for (Figure f : all_figures)
        row.cells.push_back(format_fixed(figure_value(r.stats, f), figure_decimals));
      const std::string set = fmt::format("I = {}°", row.cells.front());
      if (r.stats.toolface_undefined_count > 0) {
        t.notes.push_back(fmt::format("{}: {} point(s) with undefined toolface left out of dT.",
                                      set, r.stats.toolface_undefined_count));
      }
      if (r.stats.rejected_count > 0) {
        t.notes.push_back(fmt::format("{}: {} point(s) rejected (non-finite or zero vector).", set,
                                      r.stats.rejected_count));
      }
    }
    t.rows.push_back(std::move(row));
  }
  if (std::string note = calibration_note(e, m); !note.empty())
    t.notes.insert(t.notes.begin(), note);
  return t;
}

TextTable comparison_table(const Evaluation& e, std::size_t m, std::size_t b,
                           std::optional<double> temperature_c) {
  TextTable t;
  t.title = fmt::format("Comparison{}: {} as % of {} (|figure| / |{} figure| × 100)",
                        at_temperature(temperature_c), method_name(e.methods[m]),
                        method_name(e.methods[b]), method_name(e.methods[b]));
  t.header.push_back("I (°)");
  for (Figure f : all_figures) t.header.push_back(fmt::format("{} (%)", figure_label(f)));
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    const MethodSetResult& base = e.at(b, s);
    TextTable::Row row;
    row.cells.push_back(inclination_text(e.set_inclinations_deg[s]));
    for (Figure f : all_figures) {
      std::optional<double> p;
      if (r.available && base.available)
        p = percentage_of(figure_value(r.stats, f), figure_value(base.stats, f));
      row.cells.push_back(p ? format_fixed(*p, percent_decimals) : "n/a");
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

void write_warnings(std::ostream& out, const std::vector<std::string>& warnings,
                    ReportFormat format) {
  const char* label = format == ReportFormat::md ? "**Warning:** " : "Warning: ";
  for (const std::string& w : warnings) out << label << one_line(w) << "\n\n";
}

/// The method tables, then the comparisons, of one evaluation.
void write_evaluation_tables(std::ostream& out, const Evaluation& e,
                             const std::vector<std::pair<std::size_t, std::size_t>>& pairs,
                             ReportFormat format, std::optional<double> temperature_c) {
  for (std::size_t m = 0; m < e.methods.size(); ++m)
    render(out, method_table(e, m, temperature_c), format);
  for (const auto& [m, b] : pairs) render(out, comparison_table(e, m, b, temperature_c), format);
}

void write_tables(std::ostream& out, const Evaluation& e, const ReportOptions& options) {
  const auto pairs = comparison_pairs(e, options.baseline);  // throws before anything is written
  if (!e.source.empty()) out << "Source: " << one_line(e.source) << "\n\n";
  write_warnings(out, e.warnings, options.format);
  write_evaluation_tables(out, e, pairs, options.format, std::nullopt);
}

void write_tables(std::ostream& out, const std::vector<TemperatureEvaluation>& by_temperature,
                  const ReportOptions& options) {
  const Evaluation& first = by_temperature.front().evaluation;
  const auto pairs = comparison_pairs(first, options.baseline);  // throws before any output
  if (!first.source.empty()) out << "Source: " << one_line(first.source) << "\n\n";
  std::string grid;
  for (const TemperatureEvaluation& t : by_temperature) {
    grid += (grid.empty() ? "" : ", ") +
            describe_temperature(t.temperature_c, t.min_temperature_c, t.max_temperature_c);
  }
  out << "Temperatures: " << grid << "\n\n";
  for (const TemperatureEvaluation& t : by_temperature)
    write_warnings(out, t.evaluation.warnings, options.format);
  for (const TemperatureEvaluation& t : by_temperature)
    write_evaluation_tables(out, t.evaluation, pairs, options.format, t.temperature_c);
}

/// The CSV rows of `e`, method-major; with a temperature its field after the method's.
void write_csv_rows(std::ostream& out, const Evaluation& e, std::size_t m,
                    std::optional<double> temperature_c) {
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    out << method_name(e.methods[m]) << ',';
    if (temperature_c) out << format_shortest(*temperature_c) << ',';
    out << format_shortest(e.set_inclinations_deg[s]) << ',';
    if (!r.available) {
      out << '0' << std::string(all_figures.size(), ',') << '\n';
      continue;
    }
    out << r.stats.toolface_error_deg.count;
    for (Figure f : all_figures) out << ',' << format_shortest(figure_value(r.stats, f));
    out << '\n';
  }
}

void write_csv_header(std::ostream& out, bool with_temperature) {
  out << (with_temperature ? "method,temperature_c,inclination_deg,n" : "method,inclination_deg,n");
  for (Figure f : all_figures) out << ',' << figure_key(f);
  out << '\n';
}

void write_csv(std::ostream& out, const Evaluation& e) {
  for (const std::string& w : e.warnings) out << "# warning: " << one_line(w) << '\n';
  write_csv_header(out, false);
  for (std::size_t m = 0; m < e.methods.size(); ++m) write_csv_rows(out, e, m, std::nullopt);
}

void write_csv(std::ostream& out, const std::vector<TemperatureEvaluation>& by_temperature) {
  for (const TemperatureEvaluation& t : by_temperature) {
    for (const std::string& w : t.evaluation.warnings) out << "# warning: " << one_line(w) << '\n';
  }
  write_csv_header(out, true);
  for (std::size_t m = 0; m < by_temperature.front().evaluation.methods.size(); ++m) {
    for (const TemperatureEvaluation& t : by_temperature)
      write_csv_rows(out, t.evaluation, m, t.temperature_c);
  }
}

void write_series_json(JsonWriter& json, const balcal::SeriesStats<double>& s) {
  json.object({{"n", s.count},
               {"aver", s.mean},
               {"pp", s.peak_to_peak},
               {"sigma", s.std_dev},
               {"rms", s.rms},
               {"max_abs", s.max_abs}});
}

/// The results of method `m` on every set of `e`, each an object; with a temperature its
/// temperature_c after the method.
void write_results_json(JsonWriter& json, const Evaluation& e, std::size_t m,
                        std::optional<double> temperature_c) {
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    json.begin_object();
    json.key("method").string(method_name(e.methods[m]));
    if (temperature_c) json.key("temperature_c").number(*temperature_c);
    json.key("set_index").integer(static_cast<long long>(s));
    json.key("inclination_deg").number(e.set_inclinations_deg[s]);
    json.key("available").boolean(r.available);
    json.key("unavailable_reason");
    if (r.available) {
      json.null();
    } else {
      json.string(r.unavailable_reason);
    }
    json.key("calibration_inclination_deg").number(r.calibration_inclination_deg);
    json.key("point_count").integer(r.stats.point_count);
    json.key("toolface_undefined_count").integer(r.stats.toolface_undefined_count);
    json.key("rejected_count").integer(r.stats.rejected_count);
    json.key("dI");
    write_series_json(json, r.stats.inclination_error_deg);
    json.key("dT");
    write_series_json(json, r.stats.toolface_error_deg);
    json.key("correction");
    if (r.available && r.correction) {
      write_correction_json(json, *r.correction, r.calibration_inclination_deg);
    } else {
      json.null();
    }
    json.end_object();
  }
}

void write_warnings_json(JsonWriter& json, const std::vector<std::string>& warnings) {
  if (warnings.empty()) return;
  json.key("warnings").begin_array();
  for (const std::string& w : warnings) json.string(w);
  json.end_array();
}

void write_methods_json(JsonWriter& json, const std::vector<Method>& methods) {
  json.key("methods").begin_array(true);
  for (Method m : methods) json.string(method_name(m));
  json.end_array();
}

void write_json(std::ostream& out, const Evaluation& e) {
  JsonWriter json(out);
  json.begin_object();
  json.key("source").string(e.source);
  write_warnings_json(json, e.warnings);
  json.key("set_inclinations_deg").numbers(e.set_inclinations_deg);
  write_methods_json(json, e.methods);
  json.key("results").begin_array();
  for (std::size_t m = 0; m < e.methods.size(); ++m) write_results_json(json, e, m, std::nullopt);
  json.end_array();
  json.end_object();
  out << '\n';
}

void write_json(std::ostream& out, const std::vector<TemperatureEvaluation>& by_temperature) {
  const Evaluation& first = by_temperature.front().evaluation;
  JsonWriter json(out);
  json.begin_object();
  json.key("source").string(first.source);
  std::vector<std::string> warnings;
  for (const TemperatureEvaluation& t : by_temperature)
    warnings.insert(warnings.end(), t.evaluation.warnings.begin(), t.evaluation.warnings.end());
  write_warnings_json(json, warnings);
  json.key("temperatures").begin_array();
  for (const TemperatureEvaluation& t : by_temperature) {
    json.begin_object();
    json.key("temperature_c").number(t.temperature_c);
    json.key("min_temperature_c").number(t.min_temperature_c);
    json.key("max_temperature_c").number(t.max_temperature_c);
    json.key("set_inclinations_deg").numbers(t.evaluation.set_inclinations_deg);
    json.end_object();
  }
  json.end_array();
  write_methods_json(json, first.methods);
  json.key("results").begin_array();
  for (std::size_t m = 0; m < first.methods.size(); ++m) {
    for (const TemperatureEvaluation& t : by_temperature)
      write_results_json(json, t.evaluation, m, t.temperature_c);
  }
  json.end_array();
  json.end_object();
  out << '\n';
}

}  // namespace

void write_stats_report(std::ostream& out, const Evaluation& evaluation,
                        const ReportOptions& options) {
  switch (options.format) {
    case ReportFormat::text:
    case ReportFormat::md: write_tables(out, evaluation, options); return;
    case ReportFormat::csv: write_csv(out, evaluation); return;
    case ReportFormat::json: write_json(out, evaluation); return;
  }
}

void write_stats_report(std::ostream& out, const std::vector<TemperatureEvaluation>& by_temperature,
                        const ReportOptions& options) {
  assert(!by_temperature.empty());
  switch (options.format) {
    case ReportFormat::text:
    case ReportFormat::md: write_tables(out, by_temperature, options); return;
    case ReportFormat::csv: write_csv(out, by_temperature); return;
    case ReportFormat::json: write_json(out, by_temperature); return;
  }
}

// --- Figures ------------------------------------------------------------------------------------

namespace {

/// The names of each figure, in the order of Figure.
struct FigureNames {
  std::string_view key, label, description;
};
constexpr std::array<FigureNames, all_figures.size()> figure_names{{
    {"dI_aver", "dI_aver", "Inclination error, mean"},
    {"dI_pp", "dI_p-p", "Inclination error, peak-to-peak"},
    {"dT_aver", "dT_aver", "Toolface error, mean"},
    {"dT_pp", "dT_p-p", "Toolface error, peak-to-peak"},
    {"sigma_I", "σ_I", "Inclination error, standard deviation"},
    {"sigma_T", "σ_T", "Toolface error, standard deviation"},
}};
static_assert(all_figures.back() == Figure::sigma_T &&
              static_cast<std::size_t>(Figure::sigma_T) + 1 == figure_names.size());

const FigureNames& names_of(Figure f) noexcept { return figure_names[static_cast<std::size_t>(f)]; }

}  // namespace

std::string_view figure_key(Figure f) noexcept { return names_of(f).key; }

std::string_view figure_label(Figure f) noexcept { return names_of(f).label; }

std::string_view figure_description(Figure f) noexcept { return names_of(f).description; }

double figure_value(const balcal::ErrorStats<double>& stats, Figure f) noexcept {
  switch (f) {
    case Figure::dI_aver: return stats.inclination_error_deg.mean;
    case Figure::dI_pp: return stats.inclination_error_deg.peak_to_peak;
    case Figure::dT_aver: return stats.toolface_error_deg.mean;
    case Figure::dT_pp: return stats.toolface_error_deg.peak_to_peak;
    case Figure::sigma_I: return stats.inclination_error_deg.std_dev;
    case Figure::sigma_T: return stats.toolface_error_deg.std_dev;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::optional<double> percentage_of(double figure, double baseline) noexcept {
  if (!std::isfinite(figure) || !std::isfinite(baseline) || baseline == 0.0) return std::nullopt;
  const double p = std::abs(figure) / std::abs(baseline) * 100.0;
  if (!std::isfinite(p)) return std::nullopt;  // a tiny baseline overflows
  return p;
}

std::vector<std::pair<std::size_t, std::size_t>> comparison_pairs(const Evaluation& evaluation,
                                                                  std::optional<Method> baseline) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  const std::vector<Method>& methods = evaluation.methods;
  if (!baseline) {
    for (std::size_t m = 1; m < methods.size(); ++m) pairs.emplace_back(m, m - 1);
    return pairs;
  }
  const auto it = std::find(methods.begin(), methods.end(), *baseline);
  if (it == methods.end()) {
    std::string list;
    for (Method m : methods) list += (list.empty() ? "" : ", ") + std::string(method_name(m));
    throw InputError("baseline", 0, "",
                     fmt::format("method {} is not among the evaluated methods ({})",
                                 method_name(*baseline), list.empty() ? "none" : list));
  }
  const auto b = static_cast<std::size_t>(it - methods.begin());
  for (std::size_t m = 0; m < methods.size(); ++m) {
    if (methods[m] != *baseline) pairs.emplace_back(m, b);
  }
  return pairs;
}

// --- JSON ---------------------------------------------------------------------------------------

void write_correction_json(JsonWriter& json, const balcal::Correction<double>& correction,
                           double calibration_inclination_deg) {
  json.begin_object();
  json.key("rule").string(balcal::to_string(correction.rule()));
  json.key("calibration_inclination_deg").number(calibration_inclination_deg);
  json.key("condition").number(correction.condition());
  json.key("matrix").matrix(correction.matrix());
  const bool sectors = correction.rule() == balcal::CombineRule::sector ||
                       correction.rule() == balcal::CombineRule::blend;
  if (sectors && correction.group_count() > 0) {
    json.key("sector_origin_deg").number(correction.sector_origin_deg());
    json.key("sector_width_deg").number(360.0 / correction.group_count());
  }
  if (correction.rule() == balcal::CombineRule::blend)
    json.key("blend_half_width_deg").number(correction.blend_half_width_deg());
  json.key("groups").begin_array();
  for (int g = 0; g < correction.group_count(); ++g) {
    json.begin_object();
    json.key("matrix").matrix(correction.group_matrix(g));
    json.key("condition").number(correction.group_condition(g));
    json.key("relative_det").number(correction.group_relative_det(g));
    json.end_object();
  }
  json.end_array();
  json.end_object();
}

}  // namespace balcal::app
