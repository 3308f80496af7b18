/// \file plot_svg.cpp
/// SVG figures of an Evaluation (docs/output.md): error curves against toolface and grouped bar
/// charts comparing the methods. Plain SVG 1.1, no scripts, no external resources.

#include "report/plot_svg.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "io/output_file.hpp"
#include "report/svg_drawing.hpp"
#include "report/text_table.hpp"

namespace balcal::app {

namespace {

using figure_layout::legend_left;
using figure_layout::note_line;
using figure_layout::plot_left;
using figure_layout::plot_right;
using figure_layout::width;
constexpr int set_decimals = 3;

/// Past ten series the colours repeat with another dash pattern.
const char* dash(std::size_t i) { return dash_pattern(i / tab10_palette.size()); }

std::string set_label(double inclination_deg) {
  return fmt::format("I = {}°", format_fixed(inclination_deg, set_decimals));
}

/// nice_axis_of() with a degenerate or non-finite range widened first.
LinearAxis nice_axis(double lo, double hi, int target_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    lo = -1;
    hi = 1;
  }
  if (hi - lo <= std::max(std::abs(lo), std::abs(hi)) * 1e-9) {
    const double pad = std::max(std::abs(hi) * 0.1, 1e-6);
    lo -= pad;
    hi += pad;
  }
  return nice_axis_of(lo, hi, target_ticks);
}

/// Range of the values in [lo, hi], always including 0; (NaN, NaN) when there are none.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  bool any = false;
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    any = true;
  }
  [[nodiscard]] LinearAxis axis(int target_ticks, double top_headroom = 0) const {
    if (!any) return nice_axis(-1, 1, target_ticks);
    const double l = std::min(lo, 0.0);
    const double h = std::max(hi, 0.0);
    const double span = h - l;
    return nice_axis(l - (l < 0 ? span * top_headroom : 0), h + (h > 0 ? span * top_headroom : 0),
                     target_ticks);
  }
};

/// Axes of one panel: frame, grid, ticks with labels, axis labels.
struct Panel {
  double left, top, right, bottom;
  LinearAxis x;
  LinearAxis y;
  [[nodiscard]] double px_x(double v) const { return x.map(v, left, right); }
  [[nodiscard]] double px_y(double v) const { return y.map(v, bottom, top); }
};

void draw_y_axis(SvgDocument& svg, const Panel& p, std::string_view y_label) {
  for (double t : p.y.ticks)
    draw_y_tick(svg, p.px_y(t), p.left, p.right, xml_escape(format_fixed(t, p.y.decimals)), t == 0);
  draw_y_label(svg, p.top, p.bottom, y_label);
}

/// The x ticks of a panel, labelled with `decimals` decimals.
void draw_x_axis(SvgDocument& svg, const Panel& p, int decimals) {
  for (double t : p.x.ticks)
    draw_x_tick(svg, p.px_x(t), p.top, p.bottom, xml_escape(format_fixed(t, decimals)));
}

void draw_frame(SvgDocument& svg, const Panel& p) {
  svg.frame(p.left, p.top, p.right, p.bottom, figure_colours::axis);
}

void draw_no_data(SvgDocument& svg, const Panel& p) {
  svg.text((p.left + p.right) / 2, (p.top + p.bottom) / 2, "no data", "middle",
           fmt::format(R"(fill="{}")", figure_colours::no_data));
}

void draw_notes(SvgDocument& svg, double top, const std::vector<std::string>& notes) {
  const std::string style =
      fmt::format(R"(font-size="12" fill="{}" class="note")", figure_colours::note);
  for (std::size_t i = 0; i < notes.size(); ++i)
    svg.text(plot_left, top + note_line * static_cast<double>(i), xml_escape(notes[i]), "start",
             style);
}

std::string reason_of(const MethodSetResult& r) {
  return r.unavailable_reason.empty() ? std::string("no reason given") : r.unavailable_reason;
}

// --- Error curves -------------------------------------------------------------------------------

enum class ErrorPanel { dI, dT };

void draw_error_series(SvgDocument& svg, const Panel& p, const Evaluation& e, std::size_t m,
                       std::size_t s, ErrorPanel which) {
  const MethodSetResult& r = e.at(m, s);
  const char* c = palette_colour(s);
  const char* d = dash(s);
  svg.add(R"(<g class="series" data-method="{}" data-set="{}" data-set-index="{}" data-panel="{}">)"
          "\n",
          xml_escape(method_name(e.methods[m])),
          format_fixed(e.set_inclinations_deg[s], set_decimals), s,
          which == ErrorPanel::dI ? "dI" : "dT");
  // Evaluation lists the points in wrapped toolface order (360° next to 0°): plot them along x.
  std::vector<PointError> points = r.points;
  std::stable_sort(points.begin(), points.end(), [](const PointError& a, const PointError& b) {
    return a.toolface_ref_deg < b.toolface_ref_deg;
  });
  // Points without a defined toolface break the dT curve.
  std::vector<std::vector<std::pair<double, double>>> runs(1);
  for (const PointError& pt : points) {
    const double v = which == ErrorPanel::dI ? pt.inclination_error_deg : pt.toolface_error_deg;
    const bool ok = std::isfinite(v) && std::isfinite(pt.toolface_ref_deg) &&
                    (which == ErrorPanel::dI || pt.toolface_defined);
    if (!ok) {
      if (!runs.back().empty()) runs.emplace_back();
      continue;
    }
    runs.back().emplace_back(p.px_x(pt.toolface_ref_deg), p.px_y(v));
  }
  const std::string dash_attribute = stroke_dasharray(d);
  for (const auto& run : runs) {
    if (run.empty()) continue;
    svg.polyline(polyline_points(run), c, 1.6,
                 dash_attribute.empty() ? std::string(R"(stroke-linejoin="round")")
                                        : R"(stroke-linejoin="round" )" + dash_attribute);
  }
  svg.add(R"(<g fill="{}">)", c);
  for (const auto& run : runs) {
    for (const auto& [x, y] : run) svg.add(R"(<circle cx="{}" cy="{}" r="2"/>)", px(x), px(y));
  }
  svg.add("</g>\n</g>\n");
}

Panel error_panel(const Evaluation& e, std::size_t m, ErrorPanel which, double top, double bottom) {
  Range xr;
  Range yr;
  xr.add(0);
  xr.add(360);
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    if (!r.available) continue;
    for (const PointError& pt : r.points) {
      if (which == ErrorPanel::dT && !pt.toolface_defined) continue;
      xr.add(pt.toolface_ref_deg);
      yr.add(which == ErrorPanel::dI ? pt.inclination_error_deg : pt.toolface_error_deg);
    }
  }
  Panel p{plot_left, top, plot_right, bottom, {}, yr.axis(6, 0.02)};
  // Toolface ticks every 45° (the calibration points of ABC sit on them).
  p.x.lo = std::min(0.0, 45 * std::floor(xr.lo / 45));
  p.x.hi = std::max(360.0, 45 * std::ceil(xr.hi / 45));
  for (double t = p.x.lo; t <= p.x.hi + 1e-9; t += 45) p.x.ticks.push_back(t);
  return p;
}

void draw_error_panel(SvgDocument& svg, const Evaluation& e, std::size_t m, ErrorPanel which,
                      double top, double bottom) {
  const Panel p = error_panel(e, m, which, top, bottom);
  const bool dI = which == ErrorPanel::dI;
  svg.text(p.left, top - 10,
           dI ? "Inclination error " + svg_label("dI") : "Toolface error " + svg_label("dT"),
           "start", R"(font-weight="bold")");
  draw_x_axis(svg, p, 0);
  draw_y_axis(svg, p, dI ? "dI (°)" : "dT (°)");
  bool any = false;
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    if (!e.at(m, s).available) continue;
    draw_error_series(svg, p, e, m, s, which);
    any = true;
  }
  if (!any) draw_no_data(svg, p);
  draw_frame(svg, p);
  draw_x_label(svg, p.left, p.right, p.bottom, "Toolface position T (°)");
}

// --- Bar charts ---------------------------------------------------------------------------------

std::string bar_value_text(double v) {
  if (v == 0) return "0";
  const double a = std::abs(v);
  const int decimals = std::clamp(2 - static_cast<int>(std::floor(std::log10(a))), 0, 8);
  return format_fixed(v, decimals);  // 3 significant digits
}

// --- σ_T against temperature --------------------------------------------------------------------

/// One curve: the sets of the temperatures at one inclination.
struct TemperatureLine {
  double inclination_deg = 0;  ///< the first set's
  std::vector<long> set_of;    ///< per temperature, the set index there; −1: none
};

std::vector<TemperatureLine> temperature_curves(const std::vector<TemperatureEvaluation>& by_t,
                                                double set_tolerance_deg) {
  std::vector<TemperatureLine> curves;
  for (std::size_t k = 0; k < by_t.size(); ++k) {
    const std::vector<double>& sets = by_t[k].evaluation.set_inclinations_deg;
    for (std::size_t s = 0; s < sets.size(); ++s) {
      auto it = std::find_if(curves.begin(), curves.end(), [&](const TemperatureLine& c) {
        return std::abs(c.inclination_deg - sets[s]) <= set_tolerance_deg && c.set_of[k] < 0;
      });
      if (it == curves.end()) {
        curves.push_back({sets[s], std::vector<long>(by_t.size(), -1)});
        it = curves.end() - 1;
      }
      it->set_of[k] = static_cast<long>(s);
    }
  }
  std::stable_sort(curves.begin(), curves.end(),
                   [](const TemperatureLine& a, const TemperatureLine& b) {
                     return a.inclination_deg > b.inclination_deg;
                   });
  return curves;
}

}  // namespace

std::string render_sigma_t_temperature_plot(const std::vector<TemperatureEvaluation>& by_t,
                                            double set_tolerance_deg) {
  const std::vector<Method> methods =
      by_t.empty() ? std::vector<Method>{} : by_t.front().evaluation.methods;
  const std::vector<TemperatureLine> curves = temperature_curves(by_t, set_tolerance_deg);
  std::vector<std::string> notes;
  Range tr;
  for (const TemperatureEvaluation& t : by_t) tr.add(t.temperature_c);
  for (std::size_t m = 0; m < methods.size(); ++m) {
    for (const TemperatureEvaluation& t : by_t) {
      for (const MethodSetResult& r : t.evaluation.results) {
        if (r.method != methods[m]) continue;
        if (!r.available) {
          notes.push_back(fmt::format("{} at {}{}: unavailable: {}", method_name(methods[m]),
                                      set_label(r.set_inclination_deg),
                                      at_temperature(t.temperature_c), reason_of(r)));
        } else if (!std::isfinite(figure_value(r.stats, Figure::sigma_T))) {
          notes.push_back(fmt::format("{} at {}{}: σ_T undefined (too few points)",
                                      method_name(methods[m]), set_label(r.set_inclination_deg),
                                      at_temperature(t.temperature_c)));
        }
      }
    }
  }
  constexpr double panel_height = 220;
  constexpr double panel_gap = 95;
  constexpr double first_top = 90;
  const double panels = static_cast<double>(std::max<std::size_t>(methods.size(), 1));
  const double notes_top = first_top + panels * (panel_height + panel_gap) - 25;
  const double height = notes_top + note_line * static_cast<double>(notes.size());
  const std::string title = "σ_T: toolface error, standard deviation, against temperature";
  const std::string source = by_t.empty() ? std::string() : by_t.front().evaluation.source;

  SvgDocument svg(width, height, title);
  draw_title(svg, svg_label("σ_T") + xml_escape(title.substr(std::string("σ_T").size())),
             xml_escape("degrees against °C, one panel per method, one curve per inclination set" +
                        (source.empty() ? std::string() : " — " + source)));
  LinearAxis x = tr.any ? nice_axis(tr.lo, tr.hi, 8) : nice_axis(0, 1, 8);
  for (std::size_t m = 0; m < methods.size(); ++m) {
    const double top = first_top + static_cast<double>(m) * (panel_height + panel_gap);
    Range yr;
    for (const TemperatureEvaluation& t : by_t) {
      for (const MethodSetResult& r : t.evaluation.results) {
        if (r.method == methods[m] && r.available) yr.add(figure_value(r.stats, Figure::sigma_T));
      }
    }
    const Panel p{plot_left, top, plot_right, top + panel_height, x, yr.axis(5, 0.04)};
    svg.text(p.left, top - 10, xml_escape(std::string(method_name(methods[m]))), "start",
             R"(font-weight="bold")");
    draw_x_axis(svg, p, p.x.decimals);
    draw_y_axis(svg, p, "σ_T (°)");
    for (std::size_t c = 0; c < curves.size(); ++c) {
      std::vector<std::pair<double, double>> run;
      std::vector<std::pair<double, double>> values;  // (temperature, σ_T)
      for (std::size_t k = 0; k < by_t.size(); ++k) {
        if (curves[c].set_of[k] < 0) continue;
        const MethodSetResult& r =
            by_t[k].evaluation.at(m, static_cast<std::size_t>(curves[c].set_of[k]));
        const double v = r.available ? figure_value(r.stats, Figure::sigma_T)
                                     : std::numeric_limits<double>::quiet_NaN();
        if (!std::isfinite(v)) continue;
        values.emplace_back(by_t[k].temperature_c, v);
        run.emplace_back(p.px_x(by_t[k].temperature_c), p.px_y(v));
      }
      if (values.empty()) continue;
      svg.add(
          R"(<g class="series" data-method="{}" data-set="{}" data-set-index="{}" data-figure="sigma_T">)"
          "\n",
          xml_escape(method_name(methods[m])),
          format_fixed(curves[c].inclination_deg, set_decimals), c);
      const std::string d = stroke_dasharray(dash(c));
      svg.polyline(polyline_points(run), palette_colour(c), 1.6,
                   d.empty() ? std::string(R"(stroke-linejoin="round")")
                             : R"(stroke-linejoin="round" )" + d);
      for (std::size_t i = 0; i < run.size(); ++i) {
        svg.add(
            R"(<circle cx="{}" cy="{}" r="2.5" fill="{}" data-temperature="{}" data-value="{}"><title>{}, {}, {} °C: σ_T = {}°</title></circle>)"
            "\n",
            px(run[i].first), px(run[i].second), palette_colour(c),
            format_shortest(values[i].first), format_shortest(values[i].second),
            xml_escape(method_name(methods[m])), xml_escape(set_label(curves[c].inclination_deg)),
            format_shortest(values[i].first), format_shortest(values[i].second));
      }
      svg.add("</g>\n");
    }
    draw_frame(svg, p);
    draw_x_label(svg, p.left, p.right, p.bottom, "Temperature (°C)");
  }
  if (methods.empty())
    svg.text(plot_left, first_top + 40, "no data", "start",
             fmt::format(R"(fill="{}")", figure_colours::no_data));

  const double first_entry = draw_legend_heading(svg, first_top, "Inclination set");
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const double y = first_entry + figure_layout::legend_row * static_cast<double>(c);
    draw_legend_line(svg, y, palette_colour(c), dash(c), set_label(curves[c].inclination_deg));
  }
  draw_notes(svg, notes_top, notes);
  return svg.finish();
}

std::string render_error_plot(const Evaluation& e, std::size_t m,
                              std::optional<double> temperature_c) {
  std::vector<std::string> notes;
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = e.at(m, s);
    if (!r.available)
      notes.push_back(fmt::format("{} not shown: unavailable: {}", set_label(r.set_inclination_deg),
                                  reason_of(r)));
  }
  constexpr double panel_height = 250;
  constexpr double top1 = 90;
  constexpr double top2 = top1 + panel_height + 95;
  const double notes_top = top2 + panel_height + 70;
  const double height = notes_top + note_line * static_cast<double>(notes.size());
  const std::string name(method_name(e.methods[m]));
  const std::string title =
      name + " — attitude errors against toolface position" + at_temperature(temperature_c);

  SvgDocument svg(width, height, title);
  draw_title(svg, xml_escape(title),
             xml_escape(e.source.empty()
                            ? "errors in degrees, one curve per inclination set"
                            : "errors in degrees, one curve per inclination set — " + e.source));
  draw_error_panel(svg, e, m, ErrorPanel::dI, top1, top1 + panel_height);
  draw_error_panel(svg, e, m, ErrorPanel::dT, top2, top2 + panel_height);

  // Legend: one entry per set shown.
  double y = draw_legend_heading(svg, top1, "Inclination set");
  for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
    if (!e.at(m, s).available) continue;
    const auto [mx, my] = legend_marker(y);
    draw_legend_line(svg, y, palette_colour(s), dash(s), set_label(e.set_inclinations_deg[s]),
                     fmt::format(R"(<circle cx="{}" cy="{}" r="2.5" fill="{}"/>)"
                                 "\n",
                                 px(mx), px(my), palette_colour(s)));
    y += figure_layout::legend_row;
  }
  draw_notes(svg, notes_top, notes);
  return svg.finish();
}

std::string render_comparison_plot(const Evaluation& e, Figure f,
                                   std::optional<double> temperature_c) {
  const std::size_t sets = e.set_inclinations_deg.size();
  const std::size_t methods = e.methods.size();
  std::vector<std::string> notes;
  Range yr;
  for (std::size_t m = 0; m < methods; ++m) {
    for (std::size_t s = 0; s < sets; ++s) {
      const MethodSetResult& r = e.at(m, s);
      if (!r.available) {
        notes.push_back(fmt::format("{} at {}: unavailable: {}", method_name(e.methods[m]),
                                    set_label(r.set_inclination_deg), reason_of(r)));
      } else if (!std::isfinite(figure_value(r.stats, f))) {
        notes.push_back(fmt::format("{} at {}: {} undefined (too few points)",
                                    method_name(e.methods[m]), set_label(r.set_inclination_deg),
                                    figure_label(f)));
      } else {
        yr.add(figure_value(r.stats, f));
      }
    }
  }
  constexpr double top = figure_layout::plot_top;
  constexpr double bottom = 410;
  const double notes_top = bottom + 80;
  const double height = notes_top + note_line * static_cast<double>(notes.size());
  const std::string label(figure_label(f));
  const std::string rest = fmt::format(": {}, by method and inclination set{}",
                                       figure_description(f), at_temperature(temperature_c));

  SvgDocument svg(width, height, label + rest);
  draw_title(svg, svg_label(label) + xml_escape(rest),
             xml_escape(e.source.empty() ? "degrees" : "degrees — " + e.source));

  // Values are written vertically beyond the end of each bar, when the bars are wide enough:
  // the axis gets room for the longest.
  const double group =
      (plot_right - plot_left) / static_cast<double>(std::max<std::size_t>(sets, 1));
  const double bar = methods == 0 ? 0 : group * 0.78 / static_cast<double>(methods);
  const bool value_labels = bar >= 11;
  double label_px = 0;
  if (value_labels) {
    for (const MethodSetResult& r : e.results) {
      const double v = r.available ? figure_value(r.stats, f) : 0.0;
      if (std::isfinite(v))
        label_px = std::max(label_px, 5.4 * static_cast<double>(bar_value_text(v).size()) + 8);
    }
  }
  const double headroom = std::max(0.04, label_px / std::max(bottom - top - label_px, 1.0));
  Panel p{plot_left, top, plot_right, bottom, {}, yr.axis(6, headroom)};
  draw_y_axis(svg, p, label + " (°)");
  const double zero = p.px_y(0);
  for (std::size_t s = 0; s < sets; ++s) {
    const double group_left = p.left + group * static_cast<double>(s);
    if (s > 0)
      svg.line(group_left, p.bottom, group_left, p.bottom + figure_layout::tick_length,
               figure_colours::axis);
    svg.text(group_left + group / 2, p.bottom + 20,
             xml_escape(set_label(e.set_inclinations_deg[s])), "middle", R"(font-size="12")");
    for (std::size_t m = 0; m < methods; ++m) {
      const MethodSetResult& r = e.at(m, s);
      const double x = group_left + group * 0.11 + bar * static_cast<double>(m);
      const double v =
          r.available ? figure_value(r.stats, f) : std::numeric_limits<double>::quiet_NaN();
      if (!std::isfinite(v)) {
        svg.text(x + bar / 2, zero - 4, "n/a", "middle", R"(font-size="9" fill="#888")");
        continue;
      }
      const double y = p.px_y(v);
      svg.add(
          R"(<rect class="series" data-method="{}" data-set="{}" data-set-index="{}" data-figure="{}" )"
          R"(data-value="{}" x="{}" y="{}" width="{}" height="{}" fill="{}"><title>{}, {}: {} = {}°</title></rect>)"
          "\n",
          xml_escape(method_name(e.methods[m])),
          format_fixed(e.set_inclinations_deg[s], set_decimals), s, figure_key(f),
          format_shortest(v), px(x + 0.5), px(std::min(y, zero)), px(std::max(bar - 1, 0.5)),
          px(std::abs(zero - y)), method_colour(e.methods[m]),
          xml_escape(method_name(e.methods[m])), xml_escape(set_label(e.set_inclinations_deg[s])),
          xml_escape(label), format_shortest(v));
      if (value_labels) {
        const double lx = x + bar / 2 + 3.5;
        const double ly = v >= 0 ? y - 4 : y + 4;
        svg.text(lx, ly, xml_escape(bar_value_text(v)), v >= 0 ? "start" : "end",
                 fmt::format(R"~(font-size="9" fill="#333" transform="rotate(-90 {} {})")~", px(lx),
                             px(ly)));
      }
    }
  }
  if (sets == 0 || methods == 0) draw_no_data(svg, p);
  draw_frame(svg, p);
  svg.text((p.left + p.right) / 2, p.bottom + 46, "Inclination set", "middle");

  const double first_entry = draw_legend_heading(svg, top, "Method");
  for (std::size_t m = 0; m < methods; ++m) {
    const double y = first_entry + figure_layout::legend_row * static_cast<double>(m);
    svg.add(R"(<rect x="{}" y="{}" width="16" height="12" fill="{}"/>)"
            "\n",
            px(legend_left), px(y - 10), method_colour(e.methods[m]));
    svg.text(legend_left + 24, y, xml_escape(method_name(e.methods[m])));
  }
  draw_notes(svg, notes_top, notes);
  return svg.finish();
}

namespace {

/// The plot directory `directory`, created with its parents when missing.
std::filesystem::path plot_directory(const std::string& directory) {
  namespace fs = std::filesystem;
  const fs::path dir(directory);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec)) && !fs::is_directory(dir, ec))
    throw InputError(directory, 0, "", "`plot_directory` takes a directory, and this is not one");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw OutputError(fmt::format("{}: cannot create the plot directory: {}", directory,
                                  ec ? ec.message() : "not a directory"));
  }
  return dir;
}

/// The plots of one evaluation into `dir`, their names ending in `suffix` (before ".svg").
void write_evaluation_plots(const Evaluation& e, const std::filesystem::path& dir,
                            std::optional<double> temperature_c,
                            std::vector<std::string>& written) {
  const std::string suffix =
      temperature_c ? fmt::format("_{}C", format_shortest(*temperature_c)) : "";
  const auto write = [&](const std::string& name, const std::string& svg) {
    const std::string path = (dir / name).string();
    write_output_file(path, svg);
    written.push_back(path);
  };
  for (std::size_t m = 0; m < e.methods.size(); ++m) {
    write(fmt::format("errors_{}{}.svg", method_name(e.methods[m]), suffix),
          render_error_plot(e, m, temperature_c));
  }
  for (Figure f : all_figures) {
    write(fmt::format("compare_{}{}.svg", figure_key(f), suffix),
          render_comparison_plot(e, f, temperature_c));
  }
}

}  // namespace

std::vector<std::string> write_plots(const Evaluation& e, const std::string& directory) {
  const std::filesystem::path dir = plot_directory(directory);
  std::vector<std::string> written;
  write_evaluation_plots(e, dir, std::nullopt, written);
  return written;
}

std::vector<std::string> write_plots(const std::vector<TemperatureEvaluation>& by_temperature,
                                     const std::string& directory, double set_tolerance_deg) {
  const std::filesystem::path dir = plot_directory(directory);
  std::vector<std::string> written;
  for (const TemperatureEvaluation& t : by_temperature)
    write_evaluation_plots(t.evaluation, dir, t.temperature_c, written);
  written.push_back(write_sigma_t_temperature_plot(by_temperature, directory, set_tolerance_deg));
  return written;
}

std::string write_sigma_t_temperature_plot(const std::vector<TemperatureEvaluation>& by_temperature,
                                           const std::string& directory, double set_tolerance_deg) {
  const std::string path = (plot_directory(directory) / "sigma_T_temperature.svg").string();
  write_output_file(path, render_sigma_t_temperature_plot(by_temperature, set_tolerance_deg));
  return path;
}

}  // namespace balcal::app
