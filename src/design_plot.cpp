/// \file design_plot.cpp
/// The SVG of `balcal design --plot`: σ_T against inclination (design_plot.hpp).

#include "design_plot.hpp"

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

#include "input_error.hpp"
#include "output_file.hpp"

namespace balcal::app {

namespace {

constexpr double width = 960;
constexpr double height = 600;
constexpr double left = 90;
constexpr double right = 700;
constexpr double top = 70;
constexpr double bottom = 510;
constexpr double legend_left = 725;

/// Matplotlib's tab10, a colour per method (by enum value, as `balcal stats --plot`).
constexpr std::array<const char*, 10> palette{"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                              "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                              "#bcbd22", "#17becf"};
/// A dash pattern per calibration protocol.
constexpr std::array<const char*, 5> dashes{"", "8 4", "2 3", "10 3 2 3", "4 4"};

const char* method_colour(Method m) {
  return palette[static_cast<std::size_t>(m) % palette.size()];
}
const char* protocol_dash(std::size_t p) { return dashes[p % dashes.size()]; }

std::string px(double v) { return fmt::format("{:.2f}", v); }

std::string xml_escape(std::string_view s) {
  std::string r;
  for (const char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default: r += c;
    }
  }
  return r;
}

std::string dash_attribute(std::size_t protocol) {
  const char* d = protocol_dash(protocol);
  return *d == '\0' ? std::string() : fmt::format(R"( stroke-dasharray="{}")", d);
}

/// Linear x axis with 1, 2, 5 × 10^k ticks.
struct LinearAxis {
  double lo = 0;
  double hi = 1;
  std::vector<double> ticks;
  int decimals = 0;
  [[nodiscard]] double map(double v) const { return left + (v - lo) / (hi - lo) * (right - left); }
};

LinearAxis linear_axis(double lo, double hi) {
  if (!(hi > lo)) {
    const double pad = std::max(std::abs(lo) * 0.1, 0.1);
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / 8;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  const double step = (norm <= 1 ? 1 : norm <= 2 ? 2 : norm <= 5 ? 5 : 10) * magnitude;
  LinearAxis a;
  const long first = std::lround(std::floor(lo / step + 1e-9));
  const long last = std::lround(std::ceil(hi / step - 1e-9));
  a.lo = static_cast<double>(first) * step;
  a.hi = static_cast<double>(last) * step;
  a.decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  for (long k = first; k <= last; ++k) a.ticks.push_back(static_cast<double>(k) * step);
  return a;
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

  std::string s;
  auto out = std::back_inserter(s);
  const std::string title =
      "σ_T against inclination: prediction (lines) and Monte Carlo (markers, ±2 SE)";
  fmt::format_to(
      out,
      R"(<?xml version="1.0" encoding="UTF-8"?>)"
      "\n"
      R"(<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{0}" height="{1}" )"
      R"(viewBox="0 0 {0} {1}" font-family="DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif" )"
      R"(font-size="13" fill="#222">)"
      "\n<title>{2}</title>\n"
      R"(<rect x="0" y="0" width="{0}" height="{1}" fill="#ffffff"/>)"
      "\n",
      px(width), px(height), xml_escape(title));
  fmt::format_to(
      out,
      R"(<text x="{}" y="32" text-anchor="middle" font-size="16">σ<tspan dy="0.3em" font-size="75%">T</tspan><tspan dy="-0.3em" dx="0.3em">against inclination</tspan></text>)"
      "\n",
      px((left + right) / 2));
  std::string subtitle = "lines: prediction (error_model.hpp)";
  if (mc)
    subtitle +=
        fmt::format("; markers: Monte Carlo rms σ_T ± 2 SE, {} trials, seed {}", c.trials, c.seed);
  fmt::format_to(out,
                 R"(<text x="{}" y="52" text-anchor="middle" font-size="12" fill="#555">{}</text>)"
                 "\n",
                 px((left + right) / 2), xml_escape(subtitle));

  // Grid, ticks, frame.
  for (const double t : ya.ticks) {
    const double y = ya.map(t);
    const bool decade = std::abs(std::log10(t) - std::round(std::log10(t))) < 1e-9;
    fmt::format_to(out,
                   R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="1"/>)"
                   "\n",
                   px(left), px(y), px(right), px(y), decade ? "#d0d0d0" : "#eeeeee");
    fmt::format_to(out,
                   R"(<text x="{}" y="{}" text-anchor="end">{}</text>)"
                   "\n",
                   px(left - 6), px(y + 4), tick_label(t));
  }
  for (const double t : xa.ticks) {
    const double x = xa.map(t);
    fmt::format_to(out,
                   R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#eeeeee" stroke-width="1"/>)"
                   "\n",
                   px(x), px(top), px(x), px(bottom));
    fmt::format_to(out,
                   R"(<text x="{}" y="{}" text-anchor="middle">{:.{}f}</text>)"
                   "\n",
                   px(x), px(bottom + 18), t, xa.decimals);
  }
  fmt::format_to(
      out,
      R"(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#444" stroke-width="1"/>)"
      "\n",
      px(left), px(top), px(right - left), px(bottom - top));
  fmt::format_to(out,
                 R"(<text x="{}" y="{}" text-anchor="middle">inclination I (°)</text>)"
                 "\n",
                 px((left + right) / 2), px(bottom + 42));
  fmt::format_to(
      out,
      R"svg(<text x="{0}" y="{1}" text-anchor="middle" transform="rotate(-90 {0} {1})">σ<tspan dy="0.3em" font-size="75%">T</tspan><tspan dy="-0.3em" dx="0.3em">(°), log scale</tspan></text>)svg"
      "\n",
      px(28), px((top + bottom) / 2));
  if (!any) {
    fmt::format_to(
        out,
        R"(<text x="{}" y="{}" text-anchor="middle" fill="#a00">no positive σ_T to plot (every error term off?)</text>)"
        "\n",
        px((left + right) / 2), px((top + bottom) / 2));
  }

  // Series.
  for (std::size_t p = 0; p < layout.protocol_count; ++p) {
    const std::string protocol = protocol_label(c.calibration_inclinations_deg[p]);
    for (std::size_t m = 0; m < layout.method_count; ++m) {
      const Method method = c.methods[m];
      const char* colour = method_colour(method);
      std::string points;
      for (std::size_t k = 0; k < layout.set_count; ++k) {
        const double v = study.prediction.cells[layout.cell_index(p, m, k)].toolface.std_dev_deg;
        if (!(std::isfinite(v) && v > 0)) continue;
        if (!points.empty()) points.append(" ");
        points.append(px(xa.map(sets[k]))).append(",").append(px(ya.map(v)));
      }
      fmt::format_to(
          out,
          R"(<g class="series" data-method="{}" data-protocol="{}" data-kind="predicted">)"
          "\n",
          method_name(method), protocol);
      if (!points.empty()) {
        fmt::format_to(out,
                       R"(<polyline points="{}" fill="none" stroke="{}" stroke-width="2"{}/>)"
                       "\n",
                       points, colour, dash_attribute(p));
      }
      s += "</g>\n";
      if (!mc) continue;
      fmt::format_to(
          out,
          R"(<g class="series" data-method="{}" data-protocol="{}" data-kind="monte-carlo">)"
          "\n",
          method_name(method), protocol);
      for (std::size_t k = 0; k < layout.set_count; ++k) {
        const TrialStatistic& t = study.monte_carlo->cells[layout.cell_index(p, m, k)].sigma_T;
        if (!(std::isfinite(t.rms) && t.rms > 0)) continue;
        const double x = xa.map(sets[k]);
        const double hi = t.rms + 2 * t.rms_se;
        const double lo = t.rms - 2 * t.rms_se;
        if (lo > 0 && hi > lo) {
          fmt::format_to(
              out,
              R"(<line x1="{0}" y1="{1}" x2="{0}" y2="{2}" stroke="{3}" stroke-width="1.5"/>)"
              "\n",
              px(x), px(ya.map(lo)), px(ya.map(hi)), colour);
        }
        fmt::format_to(
            out,
            R"(<circle cx="{}" cy="{}" r="3.5" fill="#ffffff" stroke="{}" stroke-width="1.5"/>)"
            "\n",
            px(x), px(ya.map(t.rms)), colour);
      }
      s += "</g>\n";
    }
  }

  // Legend: methods by colour, protocols by dash.
  double y = top + 8;
  for (std::size_t m = 0; m < layout.method_count; ++m) {
    fmt::format_to(out,
                   R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="2"/>)"
                   "\n",
                   px(legend_left), px(y), px(legend_left + 28), px(y),
                   method_colour(c.methods[m]));
    if (mc) {
      fmt::format_to(
          out,
          R"(<circle cx="{}" cy="{}" r="3.5" fill="#ffffff" stroke="{}" stroke-width="1.5"/>)"
          "\n",
          px(legend_left + 14), px(y), method_colour(c.methods[m]));
    }
    fmt::format_to(out,
                   R"(<text x="{}" y="{}">{}</text>)"
                   "\n",
                   px(legend_left + 36), px(y + 4), xml_escape(method_name(c.methods[m])));
    y += 20;
  }
  y += 10;
  for (std::size_t p = 0; p < layout.protocol_count; ++p) {
    fmt::format_to(out,
                   R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#444" stroke-width="2"{}/>)"
                   "\n",
                   px(legend_left), px(y), px(legend_left + 28), px(y), dash_attribute(p));
    const auto& ic = c.calibration_inclinations_deg[p];
    std::string label = "Ic per set (= I)";
    if (ic) label = fmt::format("Ic = {}°", format_fixed(*ic, 3));
    fmt::format_to(out,
                   R"(<text x="{}" y="{}">{}</text>)"
                   "\n",
                   px(legend_left + 36), px(y + 4), xml_escape(label));
    y += 20;
  }
  fmt::format_to(out,
                 R"(<text x="{}" y="{}" font-size="11" fill="#555">Model: {}</text>)"
                 "\n",
                 px(left), px(height - 20), xml_escape(study.model_source));
  s += "</svg>\n";
  return s;
}

void write_design_plot(const DesignStudy& study, const std::string& path) {
  write_output_file(path, render_design_plot(study));
}

}  // namespace balcal::app
