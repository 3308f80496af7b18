#pragma once
/// \file svg_drawing.hpp
/// The SVG drawing layer of the plots (`balcal stats --plot`, plot_svg.hpp, and
/// `balcal design --plot`, design_plot.hpp): the method palette, XML escaping, labels with
/// subscripts, pixel numbers, linear axes with nice ticks, and an SVG 1.1 document with its
/// text, lines, polylines and frames. Coordinates are pixels; the output is deterministic.

#include <array>
#include <cstddef>
#include <iterator>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "study/evaluate.hpp"

namespace balcal::app {

/// Matplotlib's tab10: distinct on screen and in grey print.
inline constexpr std::array<const char*, 10> tab10_palette{
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

/// tab10 colour `i`, cyclic.
[[nodiscard]] const char* palette_colour(std::size_t i) noexcept;
/// Methods keep their colour from plot to plot and run to run: by enum value.
[[nodiscard]] const char* method_colour(Method m) noexcept;

/// `s` escaped for XML text and attribute values; control characters XML 1.0 forbids (all below
/// U+0020 but tab, newline and carriage return) become spaces.
[[nodiscard]] std::string xml_escape(std::string_view s);

/// Escaped text with "_" starting a subscript up to the next space or "(": "σ_T (°)".
[[nodiscard]] std::string svg_label(std::string_view label);

/// A pixel coordinate: 2 decimals.
[[nodiscard]] std::string px(double v);

/// `stroke-dasharray="<pattern>"`, or "" for the empty pattern (a solid line).
[[nodiscard]] std::string stroke_dasharray(std::string_view pattern);

/// "x,y x,y ..." of a polyline, 2 decimals.
[[nodiscard]] std::string polyline_points(const std::vector<std::pair<double, double>>& points);

/// A linear axis from lo to hi with its tick values and their decimals.
struct LinearAxis {
  double lo = -1;
  double hi = 1;
  int decimals = 0;
  std::vector<double> ticks;

  /// The pixel of `v` on an axis drawn from pixel `from` (lo) to `to` (hi).
  [[nodiscard]] double map(double v, double from, double to) const {
    return from + (v - lo) / (hi - lo) * (to - from);
  }
};

/// Nice ticks (1, 2 or 5 × 10^k, about `target_ticks` of them) covering [lo, hi]; the axis runs
/// from the tick at or below lo to the tick at or above hi. Precondition: lo < hi, both finite.
[[nodiscard]] LinearAxis nice_axis_of(double lo, double hi, int target_ticks);

/// An SVG 1.1 document being written: the header (size, fonts, title, white background) first.
class SvgDocument {
 public:
  SvgDocument(double width, double height, std::string_view title);

  /// Appends fmt::format(f, args...) as it is.
  template <class... Args>
  void add(fmt::format_string<Args...> f, Args&&... args) {
    fmt::format_to(std::back_inserter(text_), f, std::forward<Args>(args)...);
  }

  /// A <text> element; `markup` is already escaped (svg_label / xml_escape); an empty `anchor`
  /// leaves text-anchor out, `extra` is more attributes.
  void text(double x, double y, std::string_view markup, std::string_view anchor = "start",
            std::string_view extra = "");

  /// A <line>; `extra` is more attributes.
  void line(double x1, double y1, double x2, double y2, std::string_view stroke,
            double stroke_width = 1, std::string_view extra = "");

  /// An unfilled <polyline> through `points` (polyline_points()); `extra` is more attributes.
  void polyline(std::string_view points, std::string_view stroke, double stroke_width,
                std::string_view extra = "");

  /// An unfilled rectangle, 1 px wide, around [left, right] × [top, bottom].
  void frame(double left, double top, double right, double bottom, std::string_view stroke);

  /// The document with its closing tag.
  [[nodiscard]] std::string finish();

 private:
  std::string text_;
};

}  // namespace balcal::app
