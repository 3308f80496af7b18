// `balcal calibrate` export: text, JSON and C++ header (src/calibration/calibration_export.hpp).

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "balcal/balcal.hpp"
#include "calibration/calibration_export.hpp"
#include "calibration/calibration_file.hpp"
#include "calibration/firmware_export.hpp"
#include "io/input_error.hpp"
#include "report/report.hpp"
#include "study/evaluate.hpp"

using balcal::app::CalibrationExport;
using balcal::app::CalibrationFormat;
using balcal::app::Method;

namespace {

/// A per-process suffix for temporary files, so concurrent test runs do not collide.
const std::string& temp_suffix() {
  static const std::string suffix = std::to_string(std::random_device{}());
  return suffix;
}

namespace fs = std::filesystem;

/// A correction from readings M = K·g + b (volts at about 5 V/g, misaligned, biased).
balcal::Correction<double> correction_of(const balcal::Design<double>& design) {
  balcal::Matrix3<double> k;
  k << 5.0, 0.02, -0.01, 0.03, 4.9, 0.015, -0.02, 0.01, 5.1;
  const balcal::Vector3<double> b(0.011, -0.023, 0.037);
  std::vector<balcal::Vector3<double>> readings;
  for (const auto& p : design.position_span()) {
    readings.push_back(k * balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg) + b);
  }
  auto result = balcal::calibrate(design, std::span<const balcal::Vector3<double>>(readings));
  REQUIRE(result.ok());
  return *result.correction;
}

CalibrationExport export_of(Method method, const std::vector<double>& sets) {
  CalibrationExport c;
  c.method = method;
  c.source = "data/turntable.csv";
  for (double i : sets) {
    balcal::Design<double> d;
    switch (method) {
      case Method::TC: d = balcal::tc_design<double>(); break;
      case Method::ABC: d = balcal::abc_design<double>(i); break;
      case Method::EABC: d = balcal::eabc_design<double>(i); break;
      case Method::EABC_blend: d = balcal::eabc_blend_design<double>(i); break;
      case Method::LS: d = balcal::ls_design<double>(i); break;
      default: d = balcal::eabc_mean_design<double>(i); break;
    }
    c.entries.push_back({i, method == Method::TC ? 0.0 : i, correction_of(d)});
  }
  return c;
}

std::string cpp_of(const CalibrationExport& c, std::string_view ns = "balcal_generated") {
  std::ostringstream out;
  balcal::app::write_calibration_cpp(out, c, ns);
  return out.str();
}

/// The doubles of the brace initialiser after `name = ` (the first one found from `from`).
std::vector<double> literals_after(const std::string& text, const std::string& name,
                                   std::size_t from = 0) {
  const std::size_t at = text.find(" " + name + " = ", from);
  REQUIRE(at != std::string::npos);
  const std::size_t end = text.find(";\n", at);
  std::string init = text.substr(at + name.size() + 4, end - at - name.size() - 4);
  init = std::regex_replace(init, std::regex("//[^\n]*"), "");  // comments hold numbers too
  static const std::regex number(R"([-+]?(\d+\.\d*|\d*\.\d+|\d+)([eE][-+]?\d+)?)");
  std::vector<double> values;
  for (auto it = std::sregex_iterator(init.begin(), init.end(), number);
       it != std::sregex_iterator(); ++it) {
    values.push_back(std::strtod(it->str().c_str(), nullptr));
  }
  return values;
}

std::vector<double> row_major(const balcal::Matrix3<double>& m) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v.push_back(m(r, c));
  }
  return v;
}

bool has_compiler() {
  static const bool found = std::system("c++ --version >/dev/null 2>&1") == 0;
  return found;
}
bool have_python() {
  static const bool found = std::system("python3 -c 'pass' >/dev/null 2>&1") == 0;
  return found;
}

/// Compiles `header` with a main that uses it; true when it compiles without a warning.
bool compiles(const std::string& header, const std::string& main_body, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("balcal_test_" + name + "_" + temp_suffix());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "calibration.hpp") << header;
  std::ofstream(dir / "main.cpp") << "#include \"calibration.hpp\"\n#include \"calibration.hpp\"\n"
                                  << main_body << '\n';
  const std::string cmd = "c++ -std=c++17 -Wall -Wextra -Wpedantic -Werror -fsyntax-only '" +
                          (dir / "main.cpp").string() + "'";
  const bool ok = std::system(cmd.c_str()) == 0;
  fs::remove_all(dir);
  return ok;
}

}  // namespace

TEST_CASE("cpp export: a self-contained, deterministic header whose literals read back exactly") {
  const CalibrationExport c = export_of(Method::EABC_mean, {5.004, 0.612});
  const std::string cpp = cpp_of(c);
  CHECK(cpp == cpp_of(c));  // deterministic, no date
  CHECK(cpp.find("// Source: data/turntable.csv\n") != std::string::npos);
  CHECK(cpp.find("// Method: EABC-mean (rule: mean), 2 sets.\n") != std::string::npos);
  CHECK(cpp.find("#pragma once\n") != std::string::npos);
  CHECK(cpp.find("#include <array>\n") != std::string::npos);
  CHECK(cpp.find("namespace balcal_generated {") != std::string::npos);
  CHECK(cpp.find("inline constexpr std::array<std::array<double, 3>, 3> matrix = {{") !=
        std::string::npos);
  CHECK(cpp.find("inline constexpr int set_count = 2;") != std::string::npos);
  CHECK(std::count(cpp.begin(), cpp.end(), '{') == std::count(cpp.begin(), cpp.end(), '}'));
  CHECK(std::all_of(cpp.begin(), cpp.end(),
                    [](char ch) { return static_cast<unsigned char>(ch) < 0x80; }));

  // set1 is the second entry: its matrix, row-major, bit for bit.
  const std::size_t set1 = cpp.find("namespace set1 {");
  REQUIRE(set1 != std::string::npos);
  const auto& k = c.entries[1].correction;
  CHECK(literals_after(cpp, "matrix", set1) == row_major(k.matrix()));
  CHECK(k.matrix()(0, 1) != k.matrix()(1, 0));
  CHECK(literals_after(cpp, "condition", set1) == std::vector<double>{k.condition()});
  CHECK(literals_after(cpp, "set_inclination_deg", set1) == std::vector<double>{0.612});
  CHECK(literals_after(cpp, "group_conditions", set1) ==
        std::vector<double>{k.group_condition(0), k.group_condition(1), k.group_condition(2),
                            k.group_condition(3)});
  CHECK(literals_after(cpp, "group_relative_dets", set1).size() == 4);
  // Mean rule: no group matrices needed by the firmware.
  CHECK(cpp.find("group_matrices") == std::string::npos);
  CHECK(cpp.find(
            "set_inclinations_deg = {{set0::set_inclination_deg, set1::set_inclination_deg}};") !=
        std::string::npos);

  // Every literal has a decimal point or exponent: none reads as an int.
  CHECK(cpp.find("set_count = 2;") != std::string::npos);
  CHECK(cpp.find("= 0;") == std::string::npos);

  if (has_compiler()) {
    CHECK(compiles(cpp,
                   "static_assert(balcal_generated::set_count == 2, \"\");\n"
                   "static_assert(balcal_generated::set1::matrix[2][2] > 0.0, \"\");\n"
                   "static_assert(balcal_generated::matrices[1][0][1] == "
                   "balcal_generated::set1::matrix[0][1], \"\");\n"
                   "int main() { return balcal_generated::set0::group_count == 4 ? 0 : 1; }",
                   "cpp_mean"));
  } else {
    WARN("no C++ compiler on PATH: generated header not compiled");
  }
}

TEST_CASE("exports of the blend rule: the band's half-width, in text, json and cpp") {
  const CalibrationExport c = export_of(Method::EABC_blend, {1.206});
  const std::string cpp = cpp_of(c, "tool::calibration");
  CHECK(cpp.find("// Method: EABC-blend (rule: blend), 1 set.") != std::string::npos);
  CHECK(literals_after(cpp, "sector_origin_deg") == std::vector<double>{0.0});
  CHECK(literals_after(cpp, "blend_half_width_deg") == std::vector<double>{8.0});
  CHECK(cpp.find("group_matrices") != std::string::npos);
  std::ostringstream text;
  balcal::app::write_calibration(text, c, balcal::app::CalibrationFormat::text);
  CHECK(text.str().find("Blend: within 8° of a sector edge") != std::string::npos);
  std::ostringstream json;
  balcal::app::write_calibration(json, c, balcal::app::CalibrationFormat::json);
  CHECK(json.str().find("\"blend_half_width_deg\"") != std::string::npos);
}

TEST_CASE("cpp export: sector mode writes the group matrices with origin and width") {
  const CalibrationExport c = export_of(Method::EABC, {1.206});
  const std::string cpp = cpp_of(c, "tool::calibration");
  CHECK(cpp.find("namespace tool::calibration {") != std::string::npos);
  CHECK(cpp.find("// Method: EABC (rule: sector), 1 set.") != std::string::npos);
  CHECK(literals_after(cpp, "sector_origin_deg") == std::vector<double>{0.0});
  CHECK(literals_after(cpp, "sector_width_deg") == std::vector<double>{90.0});
  CHECK(cpp.find("// group 2: toolface [180 deg, 270 deg)") != std::string::npos);
  const auto& k = c.entries[0].correction;
  std::vector<double> expected;
  for (int g = 0; g < 4; ++g) {
    const auto v = row_major(k.group_matrix(g));
    expected.insert(expected.end(), v.begin(), v.end());
  }
  CHECK(literals_after(cpp, "group_matrices") == expected);
  if (has_compiler()) {
    CHECK(compiles(cpp,
                   "static_assert(tool::calibration::set0::group_matrices.size() == 4, \"\");\n"
                   "static_assert(tool::calibration::set0::sector_width_deg == 90.0, \"\");\n"
                   "int main() { return 0; }",
                   "cpp_sector"));
  }
}

TEST_CASE("cpp export: least squares and TC, skipped sets, bad namespaces") {
  CalibrationExport ls = export_of(Method::LS, {3.006});
  ls.skipped.push_back({0.612, "singular group 2\nsee log"});
  const std::string cpp = cpp_of(ls);
  CHECK(cpp.find("inline constexpr int group_count = 0;") != std::string::npos);
  CHECK(cpp.find("group_conditions") == std::string::npos);
  CHECK(cpp.find("// Not calibrated: set I = 0.612 deg: singular group 2?see log\n") !=
        std::string::npos);

  const std::string tc = cpp_of(export_of(Method::TC, {5.004}));
  CHECK(literals_after(tc, "calibration_inclination_deg") == std::vector<double>{0.0});
  CHECK(tc.find("calibration_inclination_deg = 0.0;") != std::string::npos);

  for (const char* bad : {"", "1abc", "a-b", "a::", "::a", "a b", "a:b"}) {
    CHECK_THROWS_AS(cpp_of(ls, bad), std::invalid_argument);
  }
  if (has_compiler()) {
    CHECK(compiles(cpp, "int main() { return balcal_generated::set0::group_count; }", "cpp_ls"));
    CalibrationExport empty;
    empty.method = Method::ABC;
    CHECK(
        compiles(cpp_of(empty), "int main() { return balcal_generated::set_count; }", "cpp_empty"));
  }
}

TEST_CASE("json export: full precision, row-major, valid") {
  const CalibrationExport c = export_of(Method::ABC, {2.0});
  std::ostringstream out;
  balcal::app::write_calibration_json(out, c);
  const std::string json = out.str();
  CHECK(
      json.rfind(
          "{\n  \"method\": \"ABC\",\n  \"rule\": \"mean\",\n  \"source\": \"data/turntable.csv\",",
          0) == 0);
  const auto& m = c.entries[0].correction.matrix();
  const std::string row0 = "[" + balcal::app::format_shortest(m(0, 0)) + ", " +
                           balcal::app::format_shortest(m(0, 1)) + ", " +
                           balcal::app::format_shortest(m(0, 2)) + "]";
  CHECK(json.find("\"matrix\": [\n          " + row0 + ",") != std::string::npos);
  CHECK(std::strtod(balcal::app::format_shortest(m(0, 1)).c_str(), nullptr) == m(0, 1));
  CHECK(json.find("\"relative_det\": ") != std::string::npos);
  CHECK(json.find("\"skipped\": []") != std::string::npos);
  if (have_python()) {
    const fs::path path =
        fs::temp_directory_path() / ("balcal_test_calibration_" + temp_suffix() + ".json");
    std::ofstream(path) << json;
    // Loads, and the numbers read back to the same matrix.
    const std::string cmd =
        "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); "
        "m=d[\"entries\"][0][\"correction\"][\"matrix\"]; "
        "sys.exit(0 if m[0][1] == " +
        fmt::format("{:.17g}", m(0, 1)) + " and m[1][0] == " + fmt::format("{:.17g}", m(1, 0)) +
        " else 1)' '" + path.string() + "'";
    CHECK(std::system(cmd.c_str()) == 0);
    fs::remove(path);
  }
}

TEST_CASE("text export: readable matrices with condition numbers") {
  CalibrationExport c = export_of(Method::EABC, {1.998});
  c.skipped.push_back({0.612, "missing position"});
  std::ostringstream out;
  balcal::app::write_calibration(out, c, CalibrationFormat::text);
  const std::string text = out.str();
  CHECK(text.find("balcal calibration: EABC (rule: sector)") != std::string::npos);
  CHECK(text.find("Source: data/turntable.csv") != std::string::npos);
  CHECK(text.find("Set I = 1.998°, calibrated at Ic = 1.998°") != std::string::npos);
  CHECK(text.find("  C (mean of the groups, condition ") != std::string::npos);
  CHECK(text.find("Sector mode: C chooses the sector by toolface, origin 0°, width 90°.") !=
        std::string::npos);
  CHECK(text.find("group 4 of 4, toolface [270°, 360°): condition ") != std::string::npos);
  CHECK(text.find("Set I = 0.612°: not calibrated: missing position") != std::string::npos);
  // The combined matrix's first row, 12 significant digits.
  const auto& m = c.entries[0].correction.matrix();
  CHECK(text.find(fmt::format("{:.12g}", m(0, 0))) != std::string::npos);
  CHECK(text.find(fmt::format("{:.12g}", m(2, 1))) != std::string::npos);
}

TEST_CASE("make_calibration_export takes the method's available sets and lists the others") {
  balcal::app::Evaluation e;
  e.source = "x.csv";
  e.set_inclinations_deg = {3.0, 1.0};
  e.methods = {Method::TC, Method::EABC_mean};
  for (Method m : e.methods) {
    for (std::size_t s = 0; s < 2; ++s) {
      balcal::app::MethodSetResult r;
      r.method = m;
      r.set_index = static_cast<int>(s);
      r.set_inclination_deg = e.set_inclinations_deg[s];
      r.available = !(m == Method::EABC_mean && s == 1);
      if (r.available) {
        r.calibration_inclination_deg = m == Method::TC ? 0.0 : 3.0;
        r.correction = correction_of(m == Method::TC ? balcal::tc_design<double>()
                                                     : balcal::eabc_mean_design<double>(3.0));
      } else {
        r.unavailable_reason = "missing position T = 15°";
      }
      e.results.push_back(r);
    }
  }
  const CalibrationExport c = balcal::app::make_calibration_export(e, Method::EABC_mean);
  CHECK(c.method == Method::EABC_mean);
  CHECK(c.source == "x.csv");
  REQUIRE(c.entries.size() == 1);
  CHECK(c.entries[0].set_inclination_deg == 3.0);
  CHECK(c.entries[0].calibration_inclination_deg == 3.0);
  CHECK(c.entries[0].correction.matrix() == e.at(1, 0).correction->matrix());
  REQUIRE(c.skipped.size() == 1);
  CHECK(c.skipped[0].set_inclination_deg == 1.0);
  CHECK(c.skipped[0].reason == "missing position T = 15°");
  CHECK_THROWS_AS(balcal::app::make_calibration_export(e, Method::LS), balcal::app::InputError);
}

TEST_CASE("firmware headers in float: no double in their code, every literal a float") {
  // A Cortex-M4F's FPU has single precision alone: one double literal or double call in the
  // float header is a software-emulated routine there (tests/target/ compiles the headers for
  // it and checks the image). Here: every rule, both languages, a table of two sets.
  const Method method = GENERATE(Method::EABC, Method::EABC_blend, Method::EABC_mean, Method::LS);
  const bool c = GENERATE(false, true);
  const std::string name(balcal::app::method_name(method));
  CAPTURE(name, c);
  const CalibrationExport e = export_of(method, {3.006, 1.206});
  balcal::app::CalibrationFileInfo info;
  info.created_utc = "2026-01-31T12:00:00Z";
  balcal::app::CalibrationFile file =
      balcal::app::make_calibration_file(e.entries[0].correction, method, info);
  file.sets[0].set_inclination_deg = file.sets[0].calibration_inclination_deg = 3.006;
  file.sets.push_back({1.206, 1.206, e.entries[1].correction, std::nullopt});
  const auto language = c ? balcal::app::FirmwareLanguage::c : balcal::app::FirmwareLanguage::cpp;
  std::ostringstream f32;
  balcal::app::write_firmware_header(f32, file, language, balcal::app::FirmwareScalar::f32);
  std::ostringstream f64;
  balcal::app::write_firmware_header(f64, file, language, balcal::app::FirmwareScalar::f64);
  // The code, without its comments.
  const auto code_of = [](const std::string& text) {
    return std::regex_replace(std::regex_replace(text, std::regex(R"(/\*[\s\S]*?\*/)"), ""),
                              std::regex("//[^\n]*"), "");
  };
  const std::string code32 = code_of(f32.str());
  const std::string code64 = code_of(f64.str());
  CHECK(code32.find("double") == std::string::npos);
  CHECK(code64.find("double") != std::string::npos);
  // Every floating literal of the float header has the f suffix; the double header has none.
  static const std::regex literal(R"((^|[^\w.])((\d+\.\d*|\.\d+|\d+)([eE][-+]?\d+)?)(f?)\b)");
  int floats = 0;
  for (auto it = std::sregex_iterator(code32.begin(), code32.end(), literal);
       it != std::sregex_iterator(); ++it) {
    const std::string number = (*it)[2].str();
    if (number.find_first_of(".eE") == std::string::npos) continue;  // an int
    CAPTURE(number);
    CHECK((*it)[5].str() == "f");
    ++floats;
  }
  CHECK(floats >= 2 * 9);  // at least the matrices of the two sets
  for (auto it = std::sregex_iterator(code64.begin(), code64.end(), literal);
       it != std::sregex_iterator(); ++it) {
    CHECK((*it)[5].str().empty());
  }
  // The float math functions in C (C++ picks std::atan2's float overload from its arguments).
  if (c) {
    CHECK(code32.find("atan2f(") != std::string::npos);
    CHECK(code32.find("hypotf(") != std::string::npos);
    CHECK(std::regex_search(code32, std::regex(R"(\b(atan2|hypot|fabs)\()")) == false);
  }
}
