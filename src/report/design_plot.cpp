/// \file design_plot.cpp
/// The SVG of `balcal design --plot`: σ_T against inclination (design_plot.hpp).

#include "report/design_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <system_error>

#include <fmt/format.h>
#include <unistd.h>

#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "report/svg_drawing.hpp"

namespace balcal::app {

namespace {

// The page and plot area of figure_layout; the design figures' own height and plot bottom.
using figure_layout::width;
constexpr double left = figure_layout::plot_left;
constexpr double right = figure_layout::plot_right;
constexpr double top = figure_layout::plot_top;
constexpr double height = 600;
constexpr double bottom = 510;

/// The x axis: nice_axis_of() with an empty range widened first.
LinearAxis linear_axis(double lo, double hi) {
  if (!(hi > lo)) {
    const double pad = std::max(std::abs(lo) * 0.1, 0.1);
    lo -= pad;
    hi += pad;
  }
  return nice_axis_of(lo, hi, 8);
}

/// Logarithmic y axis from the largest 1, 2 or 5 × 10^k below the data to the smallest above it,
/// with ticks at 1, 2 and 5 × 10^k (decades only when it spans more than three).
struct LogAxis {
  double lo = 1e-3;
  double hi = 1;
  std::vector<double> ticks;
  [[nodiscard]] double map(double v) const {
    return bottom -
           (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) * (bottom - top);
  }
};

LogAxis log_axis(double lo, double hi) {
  LogAxis a;
  if (!(lo > 0 && hi >= lo && std::isfinite(hi))) return log_axis(1e-3, 1);
  constexpr std::array<double, 3> mantissas{1, 2, 5};
  const int d_lo = static_cast<int>(std::floor(std::log10(lo))) - 1;
  const int d_hi = static_cast<int>(std::ceil(std::log10(hi))) + 1;
  std::vector<double> steps;
  for (int d = d_lo; d <= d_hi; ++d) {
    for (const double m : mantissas) steps.push_back(m * std::pow(10.0, d));
  }
  a.lo = steps.front();
  a.hi = steps.back();
  for (const double v : steps) {
    if (v <= lo * (1 + 1e-12)) a.lo = v;
  }
  for (auto it = steps.rbegin(); it != steps.rend(); ++it) {
    if (*it >= hi * (1 - 1e-12)) a.hi = *it;
  }
  if (!(a.hi > a.lo)) a.hi = a.lo * 2;
  const bool decades_only = std::log10(a.hi / a.lo) > 3.01;
  for (const double v : steps) {
    if (v < a.lo * (1 - 1e-12) || v > a.hi * (1 + 1e-12)) continue;
    const bool decade = std::abs(std::log10(v) - std::round(std::log10(v))) < 1e-9;
    if (decade || !decades_only) a.ticks.push_back(v);
  }
  return a;
}

/// The grid, ticks, frame and axis labels of a plot of σ_T (log scale, the decades' grid lines
/// emphasised) against `xa`; a note in the middle when there is nothing to plot (`any` false).
void draw_axes(SvgDocument& svg, const LinearAxis& xa, const LogAxis& ya, std::string_view x_label,
               bool any) {
  for (const double t : ya.ticks) {
    const bool decade = std::abs(std::log10(t) - std::round(std::log10(t))) < 1e-9;
    draw_y_tick(svg, ya.map(t), left, right, fmt::format("{:g}", t), decade);
  }
  for (const double t : xa.ticks)
    draw_x_tick(svg, xa.map(t, left, right), top, bottom, format_fixed(t, xa.decimals));
  svg.frame(left, top, right, bottom, figure_colours::axis);
  draw_x_label(svg, left, right, bottom, x_label);
  draw_y_label(svg, top, bottom, "σ_T (°), log scale");
  if (!any) {
    svg.text((left + right) / 2, (top + bottom) / 2,
             "no positive σ_T to plot (every error term off?)", "middle",
             fmt::format(R"(fill="{}")", figure_colours::note));
  }
}

/// The model line under a design figure.
void draw_model_source(SvgDocument& svg, const DesignStudy& study) {
  svg.text(left, height - 20, "Model: " + xml_escape(study.model_source), "",
           fmt::format(R"(font-size="11" fill="{}")", figure_colours::secondary_text));
}

/// A Monte Carlo marker: an open circle.
std::string monte_carlo_marker(double x, double y, const char* colour) {
  return fmt::format(
      R"(<circle cx="{}" cy="{}" r="3.5" fill="#ffffff" stroke="{}" stroke-width="1.5"/>)"
      "\n",
      px(x), px(y), colour);
}

}  // namespace

std::string render_design_plot(const DesignStudy& study) {
  const StudyConfig& c = study.config;
  const StudyLayout& layout = study.layout;
  const std::vector<double>& sets = c.plan.set_inclinations_deg;
  const bool mc = study.monte_carlo.has_value();

  // Ranges.
  double x_lo = std::numeric_limits<double>::infinity();
  double x_hi = -x_lo;
  for (const double v : sets) {
    x_lo = std::min(x_lo, v);
    x_hi = std::max(x_hi, v);
  }
  double y_lo = std::numeric_limits<double>::infinity();
  double y_hi = 0;
  const auto take = [&](double v) {
    if (std::isfinite(v) && v > 0) {
      y_lo = std::min(y_lo, v);
      y_hi = std::max(y_hi, v);
    }
  };
  for (std::size_t i = 0; i < layout.cells.size(); ++i) {
    take(study.prediction.cells[i].toolface.std_dev_deg);
    if (mc) {
      const TrialStatistic& t = study.monte_carlo->cells[i].sigma_T;
      take(t.rms);
      take(t.rms + 2 * t.rms_se);
      take(t.rms - 2 * t.rms_se);
    }
  }
  const bool any = y_hi > 0;
  const LinearAxis xa = linear_axis(x_lo, x_hi);
  const LogAxis ya = any ? log_axis(y_lo, y_hi) : log_axis(1e-3, 1);

  const auto x_px = [&](double v) { return xa.map(v, left, right); };
  SvgDocument svg(width, height,
                  "σ_T against inclination: prediction (lines) and Monte Carlo (markers, ±2 SE)");
  std::string subtitle = "lines: prediction (error_model.hpp)";
  if (mc)
    subtitle +=
        fmt::format("; markers: Monte Carlo rms σ_T ± 2 SE, {} trials, seed {}", c.trials, c.seed);
  draw_title(svg, svg_label("σ_T against inclination"), xml_escape(subtitle));

  draw_axes(svg, xa, ya, "inclination I (°)", any);

  // Series.
  for (std::size_t p = 0; p < layout.protocol_count; ++p) {
    const std::string protocol = protocol_label(c.calibration_inclinations_deg[p]);
    for (std::size_t m = 0; m < layout.method_count; ++m) {
      const Method method = c.methods[m];
      const char* colour = method_colour(method);
      std::vector<std::pair<double, double>> points;
      for (std::size_t k = 0; k < layout.set_count; ++k) {
        const double v = study.prediction.cells[layout.cell_index(p, m, k)].toolface.std_dev_deg;
        if (!(std::isfinite(v) && v > 0)) continue;
        points.emplace_back(x_px(sets[k]), ya.map(v));
      }
      svg.add(R"(<g class="series" data-method="{}" data-protocol="{}" data-kind="predicted">)"
              "\n",
              method_name(method), protocol);
      if (!points.empty())
        svg.polyline(polyline_points(points), colour, 2, stroke_dasharray(dash_pattern(p)));
      svg.add("</g>\n");
      if (!mc) continue;
      svg.add(R"(<g class="series" data-method="{}" data-protocol="{}" data-kind="monte-carlo">)"
              "\n",
              method_name(method), protocol);
      for (std::size_t k = 0; k < layout.set_count; ++k) {
        const TrialStatistic& t = study.monte_carlo->cells[layout.cell_index(p, m, k)].sigma_T;
        if (!(std::isfinite(t.rms) && t.rms > 0)) continue;
        const double x = x_px(sets[k]);
        const double hi = t.rms + 2 * t.rms_se;
        const double lo = t.rms - 2 * t.rms_se;
        if (lo > 0 && hi > lo) svg.line(x, ya.map(lo), x, ya.map(hi), colour, 1.5);
        svg.add("{}", monte_carlo_marker(x, ya.map(t.rms), colour));
      }
      svg.add("</g>\n");
    }
  }

  // Legend: methods by colour, protocols by dash.
  double y = draw_legend_heading(svg, top, "Method");
  for (std::size_t m = 0; m < layout.method_count; ++m) {
    const char* colour = method_colour(c.methods[m]);
    const auto [mx, my] = legend_marker(y);
    draw_legend_line(svg, y, colour, "", method_name(c.methods[m]),
                     mc ? monte_carlo_marker(mx, my, colour) : std::string());
    y += figure_layout::legend_row;
  }
  y = draw_legend_heading(svg, y, "Protocol");
  for (std::size_t p = 0; p < layout.protocol_count; ++p) {
    const auto& ic = c.calibration_inclinations_deg[p];
    std::string label = "Ic per set (= I)";
    if (ic) label = fmt::format("Ic = {}°", format_fixed(*ic, 3));
    draw_legend_line(svg, y, figure_colours::neutral_series, dash_pattern(p), label);
    y += figure_layout::legend_row;
  }
  draw_model_source(svg, study);
  return svg.finish();
}

void write_design_plot(const DesignStudy& study, const std::string& path) {
  write_output_file(path, render_design_plot(study));
}

std::string render_temperature_plot(const DesignStudy& study) {
  if (!study.temperature) return {};
  const TemperatureStudy& ts = *study.temperature;
  const StudyConfig& c = study.config;
  const StudyLayout& layout = study.layout;
  const std::vector<double>& sets = c.plan.set_inclinations_deg;
  const std::size_t set =
      static_cast<std::size_t>(std::min_element(sets.begin(), sets.end()) - sets.begin());
  const TemperatureCell& cell = ts.cells[layout.cell_index(0, 0, set)];

  // The curves: the isothermal tool, the single temperature, then the tables.
  std::vector<const TemperatureCurve*> curves{&cell.isothermal};
  for (const TemperatureCurve& curve : cell.curves) curves.push_back(&curve);
  const auto label = [&](const TemperatureCurve& curve) {
    if (curve.grid_count == 0) return std::string("isothermal");
    if (curve.grid_count == 1) return fmt::format("{:.6g} °C only", ts.single_c);
    return fmt::format("{} temperatures", curve.grid_count);
  };

  double y_lo = std::numeric_limits<double>::infinity();
  double y_hi = 0;
  for (const TemperatureCurve* curve : curves) {
    for (const TemperaturePoint& p : curve->points) {
      if (std::isfinite(p.sigma_T_deg) && p.sigma_T_deg > 0) {
        y_lo = std::min(y_lo, p.sigma_T_deg);
        y_hi = std::max(y_hi, p.sigma_T_deg);
      }
    }
  }
  const bool any = y_hi > 0;
  const LinearAxis xa = linear_axis(ts.temperatures_c.front(), ts.temperatures_c.back());
  const LogAxis ya = any ? log_axis(y_lo, y_hi) : log_axis(1e-3, 1);
  const auto x_px = [&](double v) { return xa.map(v, left, right); };

  const std::string method(method_name(c.methods[0]));
  SvgDocument svg(width, height,
                  "σ_T against temperature: calibrated at one temperature, or "
                  "a temperature table of n calibration temperatures");
  draw_title(svg, svg_label("σ_T against sensor temperature"),
             xml_escape(fmt::format("{} at I = {}°, {}; thermal part exact, random part "
                                    "isothermal; dots: calibration temperatures",
                                    method, format_fixed(sets[set], 3),
                                    protocol_label(c.calibration_inclinations_deg[0]))));
  draw_axes(svg, xa, ya, "sensor temperature t (°C)", any);

  // Legend: the isothermal tool dashed and grey, the calibrations in palette order.
  double y = draw_legend_heading(svg, top, "Calibration");
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const TemperatureCurve& curve = *curves[k];
    const char* colour = k == 0 ? figure_colours::neutral_series : palette_colour(k - 1);
    const char* pattern = dash_pattern(k == 0 ? 1 : 0);
    std::vector<std::pair<double, double>> points;
    for (std::size_t q = 0; q < curve.points.size(); ++q) {
      const double v = curve.points[q].sigma_T_deg;
      if (std::isfinite(v) && v > 0) points.emplace_back(x_px(ts.temperatures_c[q]), ya.map(v));
    }
    svg.add(R"(<g class="series" data-method="{}" data-calibration-temperatures="{}">)"
            "\n",
            method, curve.grid_count);
    if (!points.empty())
      svg.polyline(polyline_points(points), colour, 2, stroke_dasharray(pattern));
    for (const double g : curve.grid_c) {
      const auto q = static_cast<std::size_t>(
          std::lower_bound(ts.temperatures_c.begin(), ts.temperatures_c.end(), g - 1e-9) -
          ts.temperatures_c.begin());
      if (q >= curve.points.size() || !(curve.points[q].sigma_T_deg > 0)) continue;
      svg.add(R"(<circle cx="{}" cy="{}" r="3" fill="{}"/>)"
              "\n",
              px(x_px(ts.temperatures_c[q])), px(ya.map(curve.points[q].sigma_T_deg)), colour);
    }
    svg.add("</g>\n");
    draw_legend_line(svg, y, colour, pattern, label(curve));
    y += figure_layout::legend_row;
  }
  draw_model_source(svg, study);
  return svg.finish();
}

void write_temperature_plot(const DesignStudy& study, const std::string& path) {
  write_output_file(path, render_temperature_plot(study));
}

}  // namespace balcal::app
