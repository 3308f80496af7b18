#pragma once
/// \file svg_drawing.hpp
/// The SVG drawing layer of the plots (`balcal stats --plot`, plot_svg.hpp, and
/// `balcal design --plot`, design_plot.hpp): the page layout every figure shares, the palette
/// and dash patterns, XML escaping, labels with subscripts, pixel numbers, linear axes with nice
/// ticks, an SVG 1.1 document with its text, lines, polylines and frames, and the parts of a
/// figure (title, ticks, axis labels, legend entries). Coordinates are pixels; the output is
/// deterministic.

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

/// Dash patterns of series that share a colour (stroke-dasharray values; "" is solid).
inline constexpr std::array<const char*, 5> dash_patterns{"", "7 3", "2 2", "10 3 2 3", "4 4"};

/// Dash pattern `i`, cyclic.
[[nodiscard]] const char* dash_pattern(std::size_t i) noexcept;

/// The layout every figure shares, pixels: a page `width` wide; the plot area from `plot_left`
/// (room for the y tick labels and the rotated y label) to `plot_right`, its top at `plot_top`
/// below the title when it has no panel title; the legend column from `legend_left`.
namespace figure_layout {
inline constexpr double width = 960;
inline constexpr double plot_left = 90;
inline constexpr double plot_right = 780;
inline constexpr double plot_top = 80;
inline constexpr double legend_left = 800;
/// Baselines of the title (18 px bold) and the subtitle (12 px).
inline constexpr double title_y = 32;
inline constexpr double subtitle_y = 54;
/// Ticks and their labels (11 px).
inline constexpr double tick_length = 5;
inline constexpr double x_tick_label_offset = 18;  ///< below the plot's bottom
inline constexpr double y_tick_label_offset = 8;   ///< left of the plot's left edge
/// The x axis label below the plot's bottom; the rotated y axis label's x.
inline constexpr double x_label_offset = 38;
inline constexpr double y_label_x = 22;
/// Legend rows: a 26 px line sample (markers at its middle), the label 34 px right of its start.
inline constexpr double legend_row = 20;
inline constexpr double legend_heading_dy = 4;  ///< the heading's baseline below the block's top
inline constexpr double legend_first_dy = 26;   ///< the first entry's baseline below it
inline constexpr double legend_sample = 26;
inline constexpr double legend_label_offset = 34;
/// Lines of the notes under a figure.
inline constexpr double note_line = 18;
}  // namespace figure_layout

/// The colours of a figure's furniture.
namespace figure_colours {
inline constexpr const char* grid = "#e3e3e3";
inline constexpr const char* grid_major = "#888888";  ///< the zero line, decades of a log axis
inline constexpr const char* axis = "#333333";        ///< frames and tick marks
inline constexpr const char* secondary_text = "#555";
inline constexpr const char* note = "#a33";
inline constexpr const char* no_data = "#888";
inline constexpr const char* neutral_series = "#444444";  ///< a reference curve, a dash sample
}  // namespace figure_colours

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

/// The title (`title_markup`, 18 px bold) and the subtitle (`subtitle_markup`, 12 px, grey) at
/// the top left; both already escaped.
void draw_title(SvgDocument& svg, std::string_view title_markup, std::string_view subtitle_markup);

/// A vertical grid line at `x` from `top` to `bottom`, its tick mark under the plot and its
/// label (escaped) below.
void draw_x_tick(SvgDocument& svg, double x, double top, double bottom, std::string_view label);

/// A horizontal grid line at `y` from `left` to `right` (`major`: the zero line or a decade), its
/// tick mark left of the plot and its label (escaped) left of that.
void draw_y_tick(SvgDocument& svg, double y, double left, double right, std::string_view label,
                 bool major);

/// The x axis label (plain text) centred under a plot from `left` to `right` whose bottom is
/// `bottom`.
void draw_x_label(SvgDocument& svg, double left, double right, double bottom,
                  std::string_view label);

/// The y axis label (svg_label() syntax) rotated, centred on [top, bottom].
void draw_y_label(SvgDocument& svg, double top, double bottom, std::string_view label);

/// A legend heading (plain text, bold) for a legend whose block starts at `top` (the plot's top
/// for the first one); returns the baseline of its first entry.
double draw_legend_heading(SvgDocument& svg, double top, std::string_view heading);

/// A legend entry at baseline `y`: a line sample in `colour` with `dash` (a stroke-dasharray
/// pattern), `marker` (SVG elements, e.g. a circle at legend_marker(y), or "") and the label
/// (plain text).
void draw_legend_line(SvgDocument& svg, double y, std::string_view colour, std::string_view dash,
                      std::string_view label, std::string_view marker = "");

/// The middle of the line sample of the legend entry at baseline `y`, where its marker goes.
[[nodiscard]] std::pair<double, double> legend_marker(double y) noexcept;

}  // namespace balcal::app
