#pragma once
/// \file design_plot.hpp
/// `balcal design --plot FILE.svg` (docs/design.md): σ_T against the evaluated inclination, one
/// line per method (and per calibration protocol, by dash pattern): the prediction as a
/// polyline, the Monte Carlo RMS σ_T as markers with ±2 standard-error bars. Logarithmic σ_T
/// axis. Every series is a <g class="series"> with data-method, data-protocol and data-kind
/// ("predicted" or "monte-carlo"). Plain SVG 1.1, deterministic.

#include <string>

#include "design_report.hpp"

namespace balcal::app {

/// The SVG text of the plot.
[[nodiscard]] std::string render_design_plot(const DesignStudy& study);

/// Writes render_design_plot() to `path` through write_output_file() (output_file.hpp: whole or
/// not at all, never onto an input, a link or a device).
void write_design_plot(const DesignStudy& study, const std::string& path);

}  // namespace balcal::app
