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

constexpr double width = 960;
constexpr double height = 600;
constexpr double left = 90;
constexpr double right = 700;
constexpr double top = 70;
constexpr double bottom = 510;
constexpr double legend_left = 725;

/// A dash pattern per calibration protocol.
constexpr std::array<const char*, 5> dashes{"", "8 4", "2 3", "10 3 2 3", "4 4"};

std::string protocol_dash(std::size_t p) { return stroke_dasharray(dashes[p % dashes.size()]); }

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

std::string tick_label(double v) { return fmt::format("{:g}", v); }

/// The grid, ticks, frame and axis labels of a plot of σ_T (log scale) against `xa`; a note in
/// the middle when there is nothing to plot (`any` false).
void draw_axes(SvgDocument& svg, const LinearAxis& xa, const LogAxis& ya, std::string_view x_label,
               bool any) {
  const double x_mid = (left + right) / 2;
  for (const double t : ya.ticks) {
    const double y = ya.map(t);
    const bool decade = std::abs(std::log10(t) - std::round(std::log10(t))) < 1e-9;
    svg.line(left, y, right, y, decade ? "#d0d0d0" : "#eeeeee");
    svg.text(left - 6, y + 4, tick_label(t), "end");
  }
  for (const double t : xa.ticks) {
    const double x = xa.map(t, left, right);
    svg.line(x, top, x, bottom, "#eeeeee");
    svg.text(x, bottom + 18, fmt::format("{:.{}f}", t, xa.decimals), "middle");
  }
  svg.frame(left, top, right, bottom, "#444");
  svg.text(x_mid, bottom + 42, xml_escape(x_label), "middle");
  const double y_mid = (top + bottom) / 2;
  svg.text(28, y_mid, svg_label("σ_T (°), log scale"), "middle",
           fmt::format(R"~(transform="rotate(-90 {} {})")~", px(28), px(y_mid)));
  if (!any) {
    svg.text(x_mid, y_mid, "no positive σ_T to plot (every error term off?)", "middle",
             R"(fill="#a00")");
  }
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

  const double x_mid = (left + right) / 2;
  const auto x_px = [&](double v) { return xa.map(v, left, right); };
  SvgDocument svg(width, height,
                  "σ_T against inclination: prediction (lines) and Monte Carlo (markers, ±2 SE)");
  svg.add(R"(<text x="{}" y="32" text-anchor="middle" font-size="16">{}</text>)"
          "\n",
          px(x_mid), svg_label("σ_T against inclination"));
  std::string subtitle = "lines: prediction (error_model.hpp)";
  if (mc)
    subtitle +=
        fmt::format("; markers: Monte Carlo rms σ_T ± 2 SE, {} trials, seed {}", c.trials, c.seed);
  svg.add(R"(<text x="{}" y="52" text-anchor="middle" font-size="12" fill="#555">{}</text>)"
          "\n",
          px(x_mid), xml_escape(subtitle));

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
      if (!points.empty()) svg.polyline(polyline_points(points), colour, 2, protocol_dash(p));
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
        svg.add(R"(<circle cx="{}" cy="{}" r="3.5" fill="#ffffff" stroke="{}" stroke-width="1.5"/>)"
                "\n",
                px(x), px(ya.map(t.rms)), colour);
      }
      svg.add("</g>\n");
    }
  }

  // Legend: methods by colour, protocols by dash.
  double y = top + 8;
  for (std::size_t m = 0; m < layout.method_count; ++m) {
    svg.line(legend_left, y, legend_left + 28, y, method_colour(c.methods[m]), 2);
    if (mc) {
      svg.add(R"(<circle cx="{}" cy="{}" r="3.5" fill="#ffffff" stroke="{}" stroke-width="1.5"/>)"
              "\n",
              px(legend_left + 14), px(y), method_colour(c.methods[m]));
    }
    svg.text(legend_left + 36, y + 4, xml_escape(method_name(c.methods[m])), "");
    y += 20;
  }
  y += 10;
  for (std::size_t p = 0; p < layout.protocol_count; ++p) {
    svg.line(legend_left, y, legend_left + 28, y, "#444", 2, protocol_dash(p));
    const auto& ic = c.calibration_inclinations_deg[p];
    std::string label = "Ic per set (= I)";
    if (ic) label = fmt::format("Ic = {}°", format_fixed(*ic, 3));
    svg.text(legend_left + 36, y + 4, xml_escape(label), "");
    y += 20;
  }
  svg.text(left, height - 20, "Model: " + xml_escape(study.model_source), "",
           R"(font-size="11" fill="#555")");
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
    if (curve.grid_count == 0) return std::string("isothermal (calibrated at t)");
    if (curve.grid_count == 1) return fmt::format("{:.6g} °C only", ts.single_c);
    return fmt::format("table of {} temperatures", curve.grid_count);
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
  const double x_mid = (left + right) / 2;
  const auto x_px = [&](double v) { return xa.map(v, left, right); };

  const std::string method(method_name(c.methods[0]));
  SvgDocument svg(width, height,
                  "σ_T against temperature: calibrated at one temperature, or "
                  "a temperature table of n calibration temperatures");
  svg.add(R"(<text x="{}" y="32" text-anchor="middle" font-size="16">{}</text>)"
          "\n",
          px(x_mid), svg_label("σ_T against sensor temperature"));
  svg.add(R"(<text x="{}" y="52" text-anchor="middle" font-size="12" fill="#555">{}</text>)"
          "\n",
          px(x_mid),
          xml_escape(fmt::format("{} at I = {}°, {}; thermal part exact, random part isothermal",
                                 method, format_fixed(sets[set], 3),
                                 protocol_label(c.calibration_inclinations_deg[0]))));
  draw_axes(svg, xa, ya, "sensor temperature t (°C)", any);

  double y = top + 8;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const TemperatureCurve& curve = *curves[k];
    const char* colour = k == 0 ? "#444444" : palette_colour(k - 1);
    const std::string dash = k == 0 ? protocol_dash(1) : protocol_dash(0);
    std::vector<std::pair<double, double>> points;
    for (std::size_t q = 0; q < curve.points.size(); ++q) {
      const double v = curve.points[q].sigma_T_deg;
      if (std::isfinite(v) && v > 0) points.emplace_back(x_px(ts.temperatures_c[q]), ya.map(v));
    }
    svg.add(R"(<g class="series" data-method="{}" data-calibration-temperatures="{}">)"
            "\n",
            method, curve.grid_count);
    if (!points.empty()) svg.polyline(polyline_points(points), colour, 2, dash);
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
    svg.line(legend_left, y, legend_left + 28, y, colour, 2, dash);
    svg.text(legend_left + 36, y + 4, xml_escape(label(curve)), "");
    y += 20;
  }
  svg.text(legend_left, y + 10, "dots: calibration temperatures", "",
           R"(font-size="11" fill="#555")");
  svg.text(left, height - 20, "Model: " + xml_escape(study.model_source), "",
           R"(font-size="11" fill="#555")");
  return svg.finish();
}

void write_temperature_plot(const DesignStudy& study, const std::string& path) {
  write_output_file(path, render_temperature_plot(study));
}

}  // namespace balcal::app
