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

#include <string>
#include <vector>

#include "evaluate.hpp"
#include "report.hpp"

namespace balcal::app {

/// The SVG of method `method_index` (into evaluation.methods): dI and dT against toolface.
[[nodiscard]] std::string render_error_plot(const Evaluation& evaluation, std::size_t method_index);

/// The SVG bar chart of `figure` for every method and set.
[[nodiscard]] std::string render_comparison_plot(const Evaluation& evaluation, Figure figure);

/// Writes every plot into `directory` (created with its parents when missing) and returns the
/// paths written, in order: errors_<method>.svg per method, then compare_<figure>.svg per
/// figure, each through write_output_file() (output_file.hpp). Throws InputError when
/// `directory` names something that is not a directory, OutputError when it cannot be created.
std::vector<std::string> write_plots(const Evaluation& evaluation, const std::string& directory);

}  // namespace balcal::app
