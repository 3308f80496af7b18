#pragma once
/// \file plot_svg.hpp
/// `balcal stats --plot DIR` (docs/output.md): SVG figures like the paper's.
///   errors_<method>.svg   per method, dI and dT (two panels) against the toolface position
///                         0–360°, one polyline per inclination set (paper Figs. 1, 2, 4)
///   compare_<figure>.svg  per figure of the tables (dI_aver, dI_pp, dT_aver, dT_pp, sigma_I,
///                         sigma_T), grouped bars: one group per set, one bar per method
///                         (paper Figs. 3, 5)
/// Every data series is one element with class="series", data-method, data-set (the set
/// inclination, 3 decimals) and data-set-index; in the error plots also data-panel ("dI" or "dT"),
/// in the bar charts data-figure and data-value (full precision). Unavailable results are
/// left out and named in a note inside the figure. The output is deterministic.
/// Over several soak temperatures (docs/output.md) each temperature's figures carry it in their
/// title and file name, and sigma_T_temperature.svg draws σ_T against temperature per method.

#include <optional>
#include <string>
#include <vector>

#include "report/report.hpp"
#include "study/evaluate.hpp"

namespace balcal::app {

/// The SVG of method `method_index` (into evaluation.methods): dI and dT against toolface;
/// `temperature_c` (°C), when given, in the title.
[[nodiscard]] std::string render_error_plot(const Evaluation& evaluation, std::size_t method_index,
                                            std::optional<double> temperature_c = std::nullopt);

/// The SVG bar chart of `figure` for every method and set; `temperature_c` (°C) in the title.
[[nodiscard]] std::string render_comparison_plot(
    const Evaluation& evaluation, Figure figure,
    std::optional<double> temperature_c = std::nullopt);

/// The SVG of σ_T (°) against temperature (°C): one panel per method, one curve per inclination
/// set — the sets of different temperatures whose inclinations agree within
/// `set_tolerance_deg` are one curve, named by the first one's inclination. Each curve is a
/// <g class="series" data-method data-set data-set-index data-figure="sigma_T"> whose markers
/// carry data-temperature (°C) and data-value (σ_T, degrees, full precision).
/// Precondition: `by_temperature` in increasing temperature, all with the same methods.
[[nodiscard]] std::string render_sigma_t_temperature_plot(
    const std::vector<TemperatureEvaluation>& by_temperature, double set_tolerance_deg);

/// Writes every plot into `directory` (created with its parents when missing) and returns the
/// paths written, in order: errors_<method>.svg per method, then compare_<figure>.svg per
/// figure, each through write_output_file() (output_file.hpp). Throws InputError when
/// `directory` names something that is not a directory, OutputError when it cannot be created.
std::vector<std::string> write_plots(const Evaluation& evaluation, const std::string& directory);

/// Writes render_sigma_t_temperature_plot() as sigma_T_temperature.svg into `directory` (created
/// as write_plots() creates it) and returns its path.
std::string write_sigma_t_temperature_plot(const std::vector<TemperatureEvaluation>& by_temperature,
                                           const std::string& directory, double set_tolerance_deg);

/// write_plots() over temperature: per temperature its errors_<method>_<T>C.svg and
/// compare_<figure>_<T>C.svg (T the temperature as format_shortest() writes it, e.g. 25C,
/// 37.5C, -10C), then sigma_T_temperature.svg (render_sigma_t_temperature_plot()).
std::vector<std::string> write_plots(const std::vector<TemperatureEvaluation>& by_temperature,
                                     const std::string& directory, double set_tolerance_deg);

}  // namespace balcal::app
