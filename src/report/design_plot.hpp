#pragma once
/// \file design_plot.hpp
/// `balcal design --plot FILE.svg` (docs/design.md): σ_T against the evaluated inclination, one
/// line per method (and per calibration protocol, by dash pattern): the prediction as a
/// polyline, the Monte Carlo RMS σ_T as markers with ±2 standard-error bars. Logarithmic σ_T
/// axis. Every series is a <g class="series"> with data-method, data-protocol and data-kind
/// ("predicted" or "monte-carlo"). Plain SVG 1.1, deterministic.

#include <string>

#include "report/design_report.hpp"

namespace balcal::app {

/// The SVG text of the plot.
[[nodiscard]] std::string render_design_plot(const DesignStudy& study);

/// Writes render_design_plot() to `path` through write_output_file() (output_file.hpp: whole or
/// not at all, never onto an input, a link or a device).
void write_design_plot(const DesignStudy& study, const std::string& path);

/// With a temperature study (design --temperature-range): σ_T (log) against the sensor
/// temperature for the first method, the smallest evaluated inclination and the first protocol —
/// the isothermal tool, the tool calibrated at the single temperature and every table, each a
/// <g class="series"> with data-method and data-calibration-temperatures (0: isothermal), the
/// calibration temperatures as dots. Empty without a temperature study.
[[nodiscard]] std::string render_temperature_plot(const DesignStudy& study);

/// Writes render_temperature_plot() to `path` as write_design_plot() does.
void write_temperature_plot(const DesignStudy& study, const std::string& path);

}  // namespace balcal::app
