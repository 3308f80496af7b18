/// \file calibration_export.cpp
/// `balcal calibrate` output: text, JSON and C++ header (docs/output.md).

#include "calibration/calibration_export.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <ostream>
#include <stdexcept>

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "report/report.hpp"

namespace balcal::app {

namespace {

std::string_view rule_name(const CalibrationExport& c) noexcept {
  return c.entries.empty() ? "none" : balcal::to_string(c.entries.front().correction.rule());
}

bool is_sector(const balcal::Correction<double>& c) noexcept {
  return (c.rule() == balcal::CombineRule::sector || c.rule() == balcal::CombineRule::blend) &&
         c.group_count() > 0;
}

/// Toolface range of sector g, e.g. "[0, 90)", in the unit given by `degree`.
std::string sector_range(const balcal::Correction<double>& c, int g, std::string_view degree) {
  const double width = 360.0 / c.group_count();
  const double from = c.sector_origin_deg() + width * g;
  return fmt::format("[{}{}, {}{})", format_shortest(from), degree, format_shortest(from + width),
                     degree);
}

// --- text ---------------------------------------------------------------------------------------

void write_matrix_text(std::ostream& out, const balcal::Matrix3<double>& m) {
  std::array<std::string, 9> cells;
  std::size_t width = 0;
  for (int i = 0; i < 9; ++i) {
    cells[i] = fmt::format("{:.12g}", m(i / 3, i % 3));
    width = std::max(width, cells[i].size());
  }
  for (int r = 0; r < 3; ++r) {
    out << "    [";
    for (int c = 0; c < 3; ++c) out << fmt::format(" {:>{}}", cells[3 * r + c], width);
    out << " ]\n";
  }
}

// --- cpp ----------------------------------------------------------------------------------------

constexpr std::string_view cpp_matrix_type = "std::array<std::array<double, 3>, 3>";

/// A C++ double literal that reads back to `v`: {:.17g}, with ".0" when it would read as an int.
std::string cpp_double(double v) {
  if (std::isnan(v)) return "std::numeric_limits<double>::quiet_NaN()";
  if (std::isinf(v))
    return v > 0 ? "std::numeric_limits<double>::infinity()"
                 : "-std::numeric_limits<double>::infinity()";
  std::string s = fmt::format("{:.17g}", v);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

bool needs_limits(const CalibrationExport& c) {
  for (const CalibrationExport::Entry& e : c.entries) {
    const balcal::Correction<double>& k = e.correction;
    bool finite = std::isfinite(e.set_inclination_deg) &&
                  std::isfinite(e.calibration_inclination_deg) && std::isfinite(k.condition()) &&
                  k.matrix().allFinite();
    for (int g = 0; g < k.group_count(); ++g) {
      finite = finite && std::isfinite(k.group_condition(g)) &&
               std::isfinite(k.group_relative_det(g)) && k.group_matrix(g).allFinite();
    }
    if (!finite) return true;
  }
  return false;
}

bool valid_namespace(std::string_view ns) noexcept {
  if (ns.empty()) return false;
  std::size_t i = 0;
  while (true) {
    const std::size_t start = i;
    while (i < ns.size() && (std::isalnum(static_cast<unsigned char>(ns[i])) || ns[i] == '_')) ++i;
    if (i == start || std::isdigit(static_cast<unsigned char>(ns[start]))) return false;
    if (i == ns.size()) return true;
    if (ns.substr(i, 2) != "::") return false;
    i += 2;
  }
}

/// A comment line safe for any compiler: ASCII only, no line continuation.
std::string ascii_comment(std::string_view s) {
  std::string r;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    r += (u < 0x20 || u > 0x7e) ? '?' : c;
  }
  while (!r.empty() && r.back() == '\\') r.pop_back();
  return r;
}

void write_matrix_cpp(std::ostream& out, const balcal::Matrix3<double>& m,
                      std::string_view indent) {
  out << "{{\n";
  for (int r = 0; r < 3; ++r) {
    out << indent << "    {{" << cpp_double(m(r, 0)) << ", " << cpp_double(m(r, 1)) << ", "
        << cpp_double(m(r, 2)) << "}},\n";
  }
  out << indent << "}}";
}

template <class F>
void write_array_cpp(std::ostream& out, std::string_view type, std::string_view name, int n,
                     F value) {
  out << "inline constexpr std::array<" << type << ", " << n << "> " << name << " = {{";
  for (int i = 0; i < n; ++i) out << (i == 0 ? "" : ", ") << value(i);
  out << "}};\n";
}

}  // namespace

std::size_t evaluated_method_index(const Evaluation& evaluation, Method method) {
  const auto it = std::find(evaluation.methods.begin(), evaluation.methods.end(), method);
  if (it == evaluation.methods.end()) {
    throw InputError("method", 0, "",
                     fmt::format("method {} was not evaluated", method_name(method)));
  }
  return static_cast<std::size_t>(it - evaluation.methods.begin());
}

CalibrationExport make_calibration_export(const Evaluation& evaluation, Method method) {
  const std::size_t m = evaluated_method_index(evaluation, method);
  CalibrationExport c;
  c.method = method;
  c.source = evaluation.source;
  c.warnings = evaluation.warnings;
  for (std::size_t s = 0; s < evaluation.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = evaluation.at(m, s);
    if (r.available && r.correction) {
      c.entries.push_back({r.set_inclination_deg, r.calibration_inclination_deg, *r.correction});
    } else {
      c.skipped.push_back({r.set_inclination_deg,
                           r.unavailable_reason.empty() ? "no correction" : r.unavailable_reason});
    }
  }
  return c;
}

void write_calibration_text(std::ostream& out, const CalibrationExport& c) {
  out << "balcal calibration: " << method_name(c.method) << " (rule: " << rule_name(c) << ")\n";
  if (!c.source.empty()) out << "Source: " << c.source << '\n';
  for (const std::string& w : c.warnings) out << "Warning: " << w << '\n';
  out << "Apply as G = C·M, M the raw reading in the source file's unit.\n";
  for (const CalibrationExport::Entry& e : c.entries) {
    const balcal::Correction<double>& k = e.correction;
    out << fmt::format("\nSet I = {}°, calibrated at Ic = {}°\n",
                       format_fixed(e.set_inclination_deg, 3),
                       format_fixed(e.calibration_inclination_deg, 3));
    out << fmt::format("  C ({}, condition {:.6g}):\n",
                       k.rule() == balcal::CombineRule::least_squares ? "least squares"
                       : k.group_count() > 1                          ? "mean of the groups"
                                                                      : "single group",
                       k.condition());
    write_matrix_text(out, k.matrix());
    if (is_sector(k)) {
      out << fmt::format(
          "  Sector mode: C chooses the sector by toolface, origin {}°, width {}°.\n",
          format_shortest(k.sector_origin_deg()), format_shortest(360.0 / k.group_count()));
      if (k.rule() == balcal::CombineRule::blend) {
        out << fmt::format(
            "  Blend: within {}° of a sector edge the two neighbouring group matrices are "
            "blended (docs/methods.md).\n",
            format_shortest(k.blend_half_width_deg()));
      }
    }
    if (k.group_count() > 1 || is_sector(k)) {
      for (int g = 0; g < k.group_count(); ++g) {
        out << fmt::format("  group {} of {}{}: condition {:.6g}, relative determinant {:.6g}\n",
                           g + 1, k.group_count(),
                           is_sector(k) ? ", toolface " + sector_range(k, g, "°") : "",
                           k.group_condition(g), k.group_relative_det(g));
        write_matrix_text(out, k.group_matrix(g));
      }
    } else if (k.group_count() == 1) {
      out << fmt::format("  relative determinant {:.6g}\n", k.group_relative_det(0));
    }
  }
  for (const CalibrationExport::Skipped& s : c.skipped) {
    out << fmt::format("\nSet I = {}°: not calibrated: {}\n",
                       format_fixed(s.set_inclination_deg, 3), s.reason);
  }
}

void write_calibration_json(std::ostream& out, const CalibrationExport& c) {
  JsonWriter json(out);
  json.begin_object();
  json.key("method").string(method_name(c.method));
  json.key("rule").string(rule_name(c));
  json.key("source").string(c.source);
  if (!c.warnings.empty()) {
    json.key("warnings").begin_array();
    for (const std::string& w : c.warnings) json.string(w);
    json.end_array();
  }
  json.key("entries").begin_array();
  for (const CalibrationExport::Entry& e : c.entries) {
    json.begin_object();
    json.key("set_inclination_deg").number(e.set_inclination_deg);
    json.key("correction");
    write_correction_json(json, e.correction, e.calibration_inclination_deg);
    json.end_object();
  }
  json.end_array();
  json.key("skipped").begin_array();
  for (const CalibrationExport::Skipped& s : c.skipped) {
    json.begin_object();
    json.key("set_inclination_deg").number(s.set_inclination_deg);
    json.key("reason").string(s.reason);
    json.end_object();
  }
  json.end_array();
  json.end_object();
  out << '\n';
}

void write_calibration_cpp(std::ostream& out, const CalibrationExport& c, std::string_view ns) {
  if (!valid_namespace(ns)) {
    throw std::invalid_argument(fmt::format("'{}' is not a C++ namespace name", ns));
  }
  const int n = static_cast<int>(c.entries.size());
  out << "// Correction matrices generated by balcal calibrate. Do not edit: regenerate instead.\n";
  out << "// Source: " << ascii_comment(c.source.empty() ? "(unnamed)" : c.source) << '\n';
  write_warning_comments(out, c.warnings);
  out << "// Method: " << method_name(c.method) << " (rule: " << rule_name(c) << "), " << n
      << (n == 1 ? " set.\n" : " sets.\n");
  out << "// Apply as G = C * M, M the raw reading (x, y, z) in the source file's unit;\n"
         "// matrices are row-major: matrix[row][column].\n";
  for (const CalibrationExport::Skipped& s : c.skipped) {
    out << "// Not calibrated: set I = " << format_fixed(s.set_inclination_deg, 3)
        << " deg: " << ascii_comment(s.reason) << '\n';
  }
  out << "#pragma once\n\n#include <array>\n";
  if (needs_limits(c)) out << "#include <limits>\n";
  out << "\nnamespace " << ns << " {\n\n";
  out << "inline constexpr char method[] = \"" << method_name(c.method) << "\";\n";
  out << "inline constexpr char rule[] = \"" << rule_name(c) << "\";\n";
  out << "inline constexpr int set_count = " << n << ";\n";

  for (int i = 0; i < n; ++i) {
    const CalibrationExport::Entry& e = c.entries[static_cast<std::size_t>(i)];
    const balcal::Correction<double>& k = e.correction;
    out << "\n// Set " << i << ": I = " << format_fixed(e.set_inclination_deg, 3)
        << " deg, calibrated at Ic = " << format_fixed(e.calibration_inclination_deg, 3)
        << " deg.\n";
    out << "namespace set" << i << " {\n";
    out << "inline constexpr double set_inclination_deg = " << cpp_double(e.set_inclination_deg)
        << ";\n";
    out << "inline constexpr double calibration_inclination_deg = "
        << cpp_double(e.calibration_inclination_deg) << ";\n";
    out << "/// Worst condition number of the calibration readings (least squares: of the 3xN "
           "matrix).\n";
    out << "inline constexpr double condition = " << cpp_double(k.condition()) << ";\n";
    out << "/// The combined correction matrix C" << (is_sector(k) ? " (chooses the sector)" : "")
        << ".\n";
    out << "inline constexpr " << cpp_matrix_type << " matrix = ";
    write_matrix_cpp(out, k.matrix(), "");
    out << ";\n";
    const int groups = k.group_count();
    out << "inline constexpr int group_count = " << groups << ";\n";
    if (groups > 0) {
      write_array_cpp(out, "double", "group_conditions", groups,
                      [&](int g) { return cpp_double(k.group_condition(g)); });
      write_array_cpp(out, "double", "group_relative_dets", groups,
                      [&](int g) { return cpp_double(k.group_relative_det(g)); });
    }
    if (is_sector(k)) {
      out << "/// Sector g corrects toolfaces (solved with `matrix`) in\n"
             "/// [sector_origin_deg + g * sector_width_deg, sector_origin_deg + (g + 1) * "
             "sector_width_deg).\n";
      out << "inline constexpr double sector_origin_deg = " << cpp_double(k.sector_origin_deg())
          << ";\n";
      out << "inline constexpr double sector_width_deg = " << cpp_double(360.0 / groups) << ";\n";
      if (k.rule() == balcal::CombineRule::blend) {
        out << "/// Blend rule: within this many degrees of a sector edge, delta the angle from "
               "the edge,\n/// the neighbouring group gets the weight 0.5 - |tan delta| / (2 * "
               "tan(blend_half_width_deg))\n/// (docs/methods.md).\n";
        out << "inline constexpr double blend_half_width_deg = "
            << cpp_double(k.blend_half_width_deg()) << ";\n";
      }
      out << "inline constexpr std::array<" << cpp_matrix_type << ", " << groups
          << "> group_matrices = {{\n";
      for (int g = 0; g < groups; ++g) {
        out << "    // group " << g << ": toolface " << sector_range(k, g, " deg") << "\n    ";
        write_matrix_cpp(out, k.group_matrix(g), "    ");
        out << ",\n";
      }
      out << "}};\n";
    }
    out << "}  // namespace set" << i << '\n';
  }

  out << "\n/// Per set, in set order (decreasing inclination).\n";
  write_array_cpp(out, "double", "set_inclinations_deg", n,
                  [](int i) { return "set" + std::to_string(i) + "::set_inclination_deg"; });
  out << "inline constexpr std::array<" << cpp_matrix_type << ", " << n << "> matrices = {{";
  for (int i = 0; i < n; ++i) out << (i == 0 ? "" : ", ") << "set" << i << "::matrix";
  out << "}};\n";
  out << "\n}  // namespace " << ns << '\n';
}

void write_warning_comments(std::ostream& out, const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) out << "// Warning: " << ascii_comment(w) << '\n';
}

void write_calibration(std::ostream& out, const CalibrationExport& calibration,
                       CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::text: write_calibration_text(out, calibration); return;
    case CalibrationFormat::json: write_calibration_json(out, calibration); return;
    case CalibrationFormat::cpp: write_calibration_cpp(out, calibration); return;
  }
}

}  // namespace balcal::app
