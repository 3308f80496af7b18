/// \file svg_drawing.cpp
/// The SVG drawing layer of the plots (svg_drawing.hpp).

#include "report/svg_drawing.hpp"

#include <algorithm>
#include <cmath>

namespace balcal::app {

const char* palette_colour(std::size_t i) noexcept {
  return tab10_palette[i % tab10_palette.size()];
}

const char* dash_pattern(std::size_t i) noexcept { return dash_patterns[i % dash_patterns.size()]; }

const char* method_colour(Method m) noexcept { return palette_colour(static_cast<std::size_t>(m)); }

std::string xml_escape(std::string_view s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      case '\'': r += "&apos;"; break;
      default:
        r +=
            (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') ? ' ' : c;
    }
  }
  return r;
}

std::string svg_label(std::string_view label) {
  std::string r;
  bool lowered = false;  // the text position is still on the subscript's baseline
  std::size_t i = 0;
  while (i < label.size()) {
    const std::size_t u = std::min(label.find('_', i), label.size());
    if (u > i) {
      std::string_view plain = label.substr(i, u - i);
      if (lowered) {
        // Renderers collapse a space at the start of a tspan: shift by dx instead.
        const bool space = plain.front() == ' ';
        if (space) plain.remove_prefix(1);
        r += fmt::format(R"(<tspan dy="-0.3em"{}>{}</tspan>)", space ? R"( dx="0.3em")" : "",
                         xml_escape(plain));
      } else {
        r += xml_escape(plain);
      }
      lowered = false;
    }
    if (u == label.size()) break;
    const std::size_t end = std::min(label.find_first_of(" (", u), label.size());
    r += "<tspan dy=\"0.3em\" font-size=\"75%\">" + xml_escape(label.substr(u + 1, end - u - 1)) +
         "</tspan>";
    lowered = true;
    i = end;
  }
  return r;
}

std::string px(double v) { return fmt::format("{:.2f}", v); }

std::string stroke_dasharray(std::string_view pattern) {
  return pattern.empty() ? std::string() : fmt::format(R"(stroke-dasharray="{}")", pattern);
}

std::string polyline_points(const std::vector<std::pair<double, double>>& points) {
  std::string r;
  for (const auto& [x, y] : points) {
    fmt::format_to(std::back_inserter(r), "{}{:.2f},{:.2f}", r.empty() ? "" : " ", x, y);
  }
  return r;
}

LinearAxis nice_axis_of(double lo, double hi, int target_ticks) {
  const double raw = (hi - lo) / target_ticks;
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

SvgDocument::SvgDocument(double width, double height, std::string_view title) {
  add(R"(<?xml version="1.0" encoding="UTF-8"?>)"
      "\n"
      R"(<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{0}" height="{1}" )"
      R"(viewBox="0 0 {0} {1}" font-family="DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif" )"
      R"(font-size="13" fill="#222">)"
      "\n<title>{2}</title>\n"
      R"(<rect x="0" y="0" width="{0}" height="{1}" fill="#ffffff"/>)"
      "\n",
      px(width), px(height), xml_escape(title));
}

void SvgDocument::text(double x, double y, std::string_view markup, std::string_view anchor,
                       std::string_view extra) {
  add(R"(<text x="{}" y="{}"{}{}{}{}{}>{}</text>)"
      "\n",
      px(x), px(y), anchor.empty() ? "" : R"( text-anchor=")", anchor, anchor.empty() ? "" : "\"",
      extra.empty() ? "" : " ", extra, markup);
}

void SvgDocument::line(double x1, double y1, double x2, double y2, std::string_view stroke,
                       double stroke_width, std::string_view extra) {
  add(R"(<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}"{}{}/>)"
      "\n",
      px(x1), px(y1), px(x2), px(y2), stroke, stroke_width, extra.empty() ? "" : " ", extra);
}

void SvgDocument::polyline(std::string_view points, std::string_view stroke, double stroke_width,
                           std::string_view extra) {
  add(R"(<polyline points="{}" fill="none" stroke="{}" stroke-width="{}"{}{}/>)"
      "\n",
      points, stroke, stroke_width, extra.empty() ? "" : " ", extra);
}

void SvgDocument::frame(double left, double top, double right, double bottom,
                        std::string_view stroke) {
  add(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{}" stroke-width="1"/>)"
      "\n",
      px(left), px(top), px(right - left), px(bottom - top), stroke);
}

std::string SvgDocument::finish() {
  text_ += "</svg>\n";
  return std::move(text_);
}

namespace layout = figure_layout;
namespace colours = figure_colours;

void draw_title(SvgDocument& svg, std::string_view title_markup, std::string_view subtitle_markup) {
  svg.text(layout::plot_left, layout::title_y, title_markup, "start",
           R"(font-size="18" font-weight="bold")");
  svg.text(layout::plot_left, layout::subtitle_y, subtitle_markup, "start",
           fmt::format(R"(font-size="12" fill="{}")", colours::secondary_text));
}

void draw_x_tick(SvgDocument& svg, double x, double top, double bottom, std::string_view label) {
  svg.line(x, top, x, bottom, colours::grid);
  svg.line(x, bottom, x, bottom + layout::tick_length, colours::axis);
  svg.text(x, bottom + layout::x_tick_label_offset, label, "middle", R"(font-size="11")");
}

void draw_y_tick(SvgDocument& svg, double y, double left, double right, std::string_view label,
                 bool major) {
  svg.line(left, y, right, y, major ? colours::grid_major : colours::grid, major ? 1.2 : 1);
  svg.line(left - layout::tick_length, y, left, y, colours::axis);
  svg.text(left - layout::y_tick_label_offset, y + 4.5, label, "end", R"(font-size="11")");
}

void draw_x_label(SvgDocument& svg, double left, double right, double bottom,
                  std::string_view label) {
  svg.text((left + right) / 2, bottom + layout::x_label_offset, xml_escape(label), "middle");
}

void draw_y_label(SvgDocument& svg, double top, double bottom, std::string_view label) {
  const double mid = (top + bottom) / 2;
  svg.text(layout::y_label_x, mid, svg_label(label), "middle",
           fmt::format(R"~(transform="rotate(-90 {} {})")~", layout::y_label_x, px(mid)));
}

double draw_legend_heading(SvgDocument& svg, double top, std::string_view heading) {
  svg.text(layout::legend_left, top + layout::legend_heading_dy, xml_escape(heading), "start",
           R"(font-weight="bold")");
  return top + layout::legend_first_dy;
}

std::pair<double, double> legend_marker(double y) noexcept {
  return {layout::legend_left + layout::legend_sample / 2, y - 4};
}

void draw_legend_line(SvgDocument& svg, double y, std::string_view colour, std::string_view dash,
                      std::string_view label, std::string_view marker) {
  svg.line(layout::legend_left, y - 4, layout::legend_left + layout::legend_sample, y - 4, colour,
           2, stroke_dasharray(dash));
  svg.add("{}", marker);
  svg.text(layout::legend_left + layout::legend_label_offset, y, xml_escape(label));
}

}  // namespace balcal::app
