#pragma once
/// \file report.hpp
/// `balcal stats` reports (docs/output.md): the paper's error tables per method and inclination
/// set as aligned text, GitHub markdown, CSV or JSON, plus a comparison of each method against a
/// baseline in percent. Also the small toolkit the plots and the calibration export share: the
/// figures of a table and a correction as JSON (the JSON writer is io/json_writer.hpp's, the
/// number formatting that never prints "nan"/"inf" io/shortest_text.hpp's).

#include <array>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "balcal/correction.hpp"
#include "balcal/stats.hpp"
#include "io/json_writer.hpp"
#include "io/shortest_text.hpp"
#include "study/evaluate.hpp"

namespace balcal::app {

// --- Report options -----------------------------------------------------------------------------

/// Output format of the `stats` and `design` reports.
enum class ReportFormat { text, md, csv, json };

struct ReportOptions {
  ReportFormat format = ReportFormat::text;
  /// Comparison baseline (text and md only). nullopt: each method against the method listed
  /// before it in Evaluation::methods (TC, ABC, EABC gives ABC vs TC and EABC vs ABC, as the
  /// paper does). A method: every other method against that one; it must be among
  /// Evaluation::methods.
  std::optional<Method> baseline;
};

/// Writes the report of `evaluation` in `options.format` (docs/output.md).
/// Throws InputError when options.baseline is set but not among evaluation.methods.
void write_stats_report(std::ostream& out, const Evaluation& evaluation,
                        const ReportOptions& options);

/// The report of an evaluation per soak temperature (docs/output.md, "Several temperatures"):
/// the same tables as write_stats_report() for each temperature in turn, each titled with its
/// temperature, °C; csv and json with a temperature_c field. Precondition: `by_temperature` in
/// increasing temperature, all with the same methods. Throws InputError as write_stats_report().
void write_stats_report(std::ostream& out, const std::vector<TemperatureEvaluation>& by_temperature,
                        const ReportOptions& options);

// --- The figures of the paper's tables ----------------------------------------------------------

/// The six figures of the paper's Tables 1–3, in their column order.
enum class Figure { dI_aver, dI_pp, dT_aver, dT_pp, sigma_I, sigma_T };

inline constexpr std::array<Figure, 6> all_figures{Figure::dI_aver, Figure::dI_pp,
                                                   Figure::dT_aver, Figure::dT_pp,
                                                   Figure::sigma_I, Figure::sigma_T};

/// Machine name, as in the CSV header: "dI_aver", "dI_pp", "dT_aver", "dT_pp", "sigma_I",
/// "sigma_T".
[[nodiscard]] std::string_view figure_key(Figure f) noexcept;
/// Human label, as in the paper: "dI_aver", "dI_p-p", "dT_aver", "dT_p-p", "σ_I", "σ_T".
[[nodiscard]] std::string_view figure_label(Figure f) noexcept;
/// Longer description for plot titles, e.g. "toolface error peak-to-peak dT_p-p".
[[nodiscard]] std::string_view figure_description(Figure f) noexcept;
/// The figure's value in degrees (NaN when the series has too few points).
[[nodiscard]] double figure_value(const balcal::ErrorStats<double>& stats, Figure f) noexcept;

/// |figure| / |baseline| × 100; nullopt when either is not finite or the baseline is 0.
[[nodiscard]] std::optional<double> percentage_of(double figure, double baseline) noexcept;

/// The results that are compared in the report: (method index, baseline method index) pairs
/// into evaluation.methods, following the rule of ReportOptions::baseline.
/// Throws InputError when `baseline` is set but not among evaluation.methods.
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> comparison_pairs(
    const Evaluation& evaluation, std::optional<Method> baseline);

// format_fixed() and format_shortest(): io/shortest_text.hpp.

// --- JSON ------------------------------------------------------------------------------------

/// Writes a correction as a JSON object: rule, matrix (row-major), condition, the calibration
/// inclination, sector origin and width (sector rule), and each group's matrix, condition number
/// and relative determinant. Shared by the stats report and the calibration export.
void write_correction_json(JsonWriter& json, const balcal::Correction<double>& correction,
                           double calibration_inclination_deg);

}  // namespace balcal::app
