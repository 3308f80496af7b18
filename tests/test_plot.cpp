// SVG plots of an evaluation (src/report/plot_svg.hpp, docs/output.md).

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "report/plot_svg.hpp"

using balcal::app::Evaluation;
using balcal::app::Figure;
using balcal::app::Method;
using balcal::app::MethodSetResult;

namespace {

/// A per-process suffix for temporary files, so concurrent test runs do not collide.
const std::string& temp_suffix() {
  static const std::string suffix = std::to_string(std::random_device{}());
  return suffix;
}

namespace fs = std::filesystem;

/// Three methods on three sets with sinusoidal errors over 73 toolface positions (0°..360° in
/// 5° steps, as the paper's sets); ABC is unavailable on the last set, and EABC's first set has
/// one point without a toolface.
Evaluation sample_evaluation() {
  Evaluation e;
  e.source = "sample <turntable> & co.csv";
  e.set_inclinations_deg = {5.004, 1.998, 0.612};
  e.methods = {Method::TC, Method::ABC, Method::EABC};
  for (std::size_t m = 0; m < e.methods.size(); ++m) {
    for (std::size_t s = 0; s < e.set_inclinations_deg.size(); ++s) {
      MethodSetResult r;
      r.method = e.methods[m];
      r.set_index = static_cast<int>(s);
      r.set_inclination_deg = e.set_inclinations_deg[s];
      r.available = !(m == 1 && s == 2);
      if (!r.available) {
        r.unavailable_reason = "missing position T = 45° <in file>";
        e.results.push_back(r);
        continue;
      }
      const double amplitude = 0.3 * static_cast<double>(s + 1) / static_cast<double>(m + 1);
      balcal::ErrorAccumulator<double> acc;
      for (int k = 0; k <= 72; ++k) {
        balcal::app::PointError p;
        p.inclination_ref_deg = r.set_inclination_deg;
        p.toolface_ref_deg = 5.0 * k;
        p.inclination_error_deg = 0.01 * std::sin(balcal::deg_to_rad(2 * p.toolface_ref_deg)) /
                                  static_cast<double>(m + 1);
        p.toolface_defined = !(m == 2 && s == 0 && k == 30);
        p.toolface_error_deg =
            p.toolface_defined
                ? amplitude * std::sin(balcal::deg_to_rad(p.toolface_ref_deg +
                                                          20.0 * static_cast<double>(s)))
                : 0.0;
        r.points.push_back(p);
        const balcal::AttitudeDeg<double> solved{p.inclination_ref_deg + p.inclination_error_deg,
                                                 p.toolface_ref_deg + p.toolface_error_deg,
                                                 p.toolface_defined
                                                     ? balcal::AttitudeStatus::ok
                                                     : balcal::AttitudeStatus::toolface_undefined};
        acc.add(p.inclination_ref_deg, p.toolface_ref_deg, solved);
      }
      r.stats = acc.result();
      e.results.push_back(r);
    }
  }
  return e;
}

/// Occurrences of `needle` in `text`.
std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t i = text.find(needle); i != std::string::npos;
       i = text.find(needle, i + needle.size()))
    ++n;
  return n;
}

std::string series_attr(std::string_view method, std::string_view set) {
  return "class=\"series\" data-method=\"" + std::string(method) + "\" data-set=\"" +
         std::string(set) + "\"";
}

bool have_python() {
  static const bool found = std::system("python3 -c 'pass' >/dev/null 2>&1") == 0;
  return found;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / (name + "_" + temp_suffix());
  fs::remove_all(dir);
  return dir;
}

}  // namespace

TEST_CASE("error plot: one dI and one dT series per available set, unavailable sets noted") {
  const Evaluation e = sample_evaluation();
  const std::string tc = balcal::app::render_error_plot(e, 0);
  CHECK(tc.rfind("<?xml", 0) == 0);
  CHECK(count(tc, "class=\"series\"") == 6);
  for (const char* set : {"5.004", "1.998", "0.612"}) {
    CHECK(count(tc, series_attr("TC", set)) == 2);
    CHECK(count(tc, series_attr("TC", set) + " data-set-index") == 2);
  }
  CHECK(count(tc, "data-panel=\"dI\"") == 3);
  CHECK(count(tc, "data-panel=\"dT\"") == 3);
  CHECK(count(tc, ">I = 5.004°</text>") == 1);  // legend
  CHECK(tc.find("Toolface position T (°)") != std::string::npos);
  CHECK(tc.find("TC — attitude errors against toolface position") != std::string::npos);
  CHECK(tc.find("sample &lt;turntable&gt; &amp; co.csv") != std::string::npos);

  const std::string abc = balcal::app::render_error_plot(e, 1);
  CHECK(count(abc, "class=\"series\"") == 4);
  CHECK(count(abc, series_attr("ABC", "0.612")) == 0);
  CHECK(abc.find("I = 0.612° not shown: unavailable: missing position T = 45° &lt;in file&gt;") !=
        std::string::npos);
  CHECK(count(abc, ">I = 0.612°</text>") == 0);  // not in the legend either
}

TEST_CASE("error plot: a point without toolface breaks the dT curve, not the dI curve") {
  const std::string eabc = balcal::app::render_error_plot(sample_evaluation(), 2);
  const std::string open =
      series_attr("EABC", "5.004") + " data-set-index=\"0\" data-panel=\"dT\">";
  const std::size_t begin = eabc.find(open);
  REQUIRE(begin != std::string::npos);
  const std::string group = eabc.substr(begin, eabc.find("</g>\n</g>", begin) - begin);
  CHECK(count(group, "<polyline") == 2);
  CHECK(count(group, "<circle") == 72);

  const std::string open_dI =
      series_attr("EABC", "5.004") + " data-set-index=\"0\" data-panel=\"dI\">";
  const std::size_t begin_dI = eabc.find(open_dI);
  REQUIRE(begin_dI != std::string::npos);
  const std::string group_dI = eabc.substr(begin_dI, eabc.find("</g>\n</g>", begin_dI) - begin_dI);
  CHECK(count(group_dI, "<polyline") == 1);
  CHECK(count(group_dI, "<circle") == 73);
}

TEST_CASE("comparison plot: one bar per method and available set, with its value") {
  const Evaluation e = sample_evaluation();
  const std::string svg = balcal::app::render_comparison_plot(e, Figure::dT_pp);
  CHECK(count(svg, "class=\"series\"") == 8);  // 3 × 3 − ABC at 0.612°
  for (const char* m : {"TC", "ABC", "EABC"}) {
    for (const char* s : {"5.004", "1.998", "0.612"}) {
      const std::size_t expected = std::string(m) == "ABC" && std::string(s) == "0.612" ? 0 : 1;
      CHECK(count(svg, series_attr(m, s)) == expected);
    }
  }
  CHECK(count(svg, "data-figure=\"dT_pp\"") == 8);
  // The bar's value is the figure, full precision.
  const double tc_pp = e.at(0, 1).stats.toolface_error_deg.peak_to_peak;
  CHECK(svg.find(series_attr("TC", "1.998") +
                 " data-set-index=\"1\" data-figure=\"dT_pp\" data-value=\"" +
                 balcal::app::format_shortest(tc_pp) + "\"") != std::string::npos);
  CHECK(svg.find("ABC at I = 0.612°: unavailable: missing position T = 45° &lt;in file&gt;") !=
        std::string::npos);
  CHECK(svg.find(">Method</text>") != std::string::npos);
  CHECK(svg.find("dT<tspan dy=\"0.3em\" font-size=\"75%\">p-p</tspan><tspan dy=\"-0.3em\" "
                 "dx=\"0.3em\">(°)</tspan>") != std::string::npos);  // y label with subscript
}

TEST_CASE("comparison plot: a NaN figure is left out with a note") {
  Evaluation e = sample_evaluation();
  e.results[0].stats.toolface_error_deg.std_dev = std::numeric_limits<double>::quiet_NaN();
  const std::string svg = balcal::app::render_comparison_plot(e, Figure::sigma_T);
  CHECK(count(svg, "class=\"series\"") == 7);
  CHECK(svg.find("TC at I = 5.004°: σ_T undefined (too few points)") != std::string::npos);
  CHECK(svg.find("nan") == std::string::npos);
  CHECK(svg.find("inf") == std::string::npos);
}

TEST_CASE("plots are deterministic") {
  const Evaluation e = sample_evaluation();
  CHECK(balcal::app::render_error_plot(e, 0) == balcal::app::render_error_plot(e, 0));
  CHECK(balcal::app::render_comparison_plot(e, Figure::sigma_T) ==
        balcal::app::render_comparison_plot(e, Figure::sigma_T));
}

TEST_CASE("write_plots writes one file per method and figure; the files parse as XML") {
  const Evaluation e = sample_evaluation();
  const fs::path dir = fresh_dir("balcal_test_plots") / "nested";
  const auto written = balcal::app::write_plots(e, dir.string());
  const std::vector<std::string> names{
      "errors_TC.svg",       "errors_ABC.svg",      "errors_EABC.svg",
      "compare_dI_aver.svg", "compare_dI_pp.svg",   "compare_dT_aver.svg",
      "compare_dT_pp.svg",   "compare_sigma_I.svg", "compare_sigma_T.svg"};
  REQUIRE(written.size() == names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    CHECK(fs::path(written[i]).filename() == names[i]);
    CHECK(fs::file_size(written[i]) > 1000);
  }
  std::ifstream in(dir / "errors_TC.svg");
  std::stringstream content;
  content << in.rdbuf();
  CHECK(content.str() == balcal::app::render_error_plot(e, 0));

  if (!have_python()) {
    WARN("python3 not found: SVG not checked as XML");
  } else {
    // Parses every file and counts the series per (method, set[, panel]): exactly one each.
    const fs::path script = dir / "check.py";
    std::ofstream(script) << R"(import sys, collections, xml.etree.ElementTree as ET
for path in sys.argv[1:]:
    root = ET.parse(path).getroot()
    seen = collections.Counter()
    for el in root.iter():
        if el.get('class') == 'series':
            seen[(el.get('data-method'), el.get('data-set'), el.get('data-panel'))] += 1
    if not seen or any(n != 1 for n in seen.values()):
        sys.exit(path + ': ' + repr(seen))
)";
    std::string cmd = "python3 '" + script.string() + "'";
    for (const auto& w : written) cmd += " '" + w + "'";
    CHECK(std::system(cmd.c_str()) == 0);
  }
  fs::remove_all(dir.parent_path());
}

TEST_CASE("write_plots: an unwritable directory is a clear error") {
  const fs::path base = fresh_dir("balcal_test_plots_blocked");
  fs::create_directories(base);
  std::ofstream(base / "file") << "x";
  const std::string bad = (base / "file" / "plots").string();
  CHECK_THROWS_AS(balcal::app::write_plots(sample_evaluation(), bad), std::runtime_error);
  CHECK_THROWS_WITH(balcal::app::write_plots(sample_evaluation(), bad),
                    Catch::Contains("cannot create the plot directory") && Catch::Contains(bad));
  fs::remove_all(base);
}

TEST_CASE("plots of an evaluation without sets or results still render") {
  Evaluation e;
  e.methods = {Method::TC};
  const std::string err = balcal::app::render_error_plot(e, 0);
  CHECK(count(err, "class=\"series\"") == 0);
  CHECK(err.find("no data") != std::string::npos);
  const std::string bars = balcal::app::render_comparison_plot(e, Figure::dI_pp);
  CHECK(count(bars, "class=\"series\"") == 0);
  CHECK(bars.find("</svg>") != std::string::npos);
}

TEST_CASE(
    "sigma_T against temperature: a panel per method, a curve per set matched across "
    "temperatures within the set tolerance, the values of the tables") {
  using balcal::app::TemperatureEvaluation;
  const Evaluation cold = sample_evaluation();
  Evaluation hot = sample_evaluation();
  for (double& i : hot.set_inclinations_deg) i += 0.01;  // within 0.05 deg of the cold sets
  for (MethodSetResult& r : hot.results) r.set_inclination_deg += 0.01;
  const std::vector<TemperatureEvaluation> by_t{{25, 24.9, 25.1, cold}, {150, 150, 150, hot}};

  const std::string svg = balcal::app::render_sigma_t_temperature_plot(by_t, 0.05);
  CHECK(svg.find("Temperature (°C)") != std::string::npos);
  // 3 methods x 3 sets, but ABC has no figure on the last set at either temperature: 8 curves.
  const auto curves = [](const std::string& text) {
    std::size_t n = 0;
    for (auto at = text.find(R"(class="series")"); at != std::string::npos;
         at = text.find(R"(class="series")", at + 1))
      ++n;
    return n;
  };
  CHECK(curves(svg) == 8);
  const auto eabc = svg.find(R"(data-method="EABC" data-set="1.998" data-set-index="1")");
  REQUIRE(eabc != std::string::npos);
  const double sigma = cold.at(2, 1).stats.toolface_error_deg.std_dev;
  CHECK(
      svg.find("data-temperature=\"25\" data-value=\"" + balcal::app::format_shortest(sigma) + "\"",
               eabc) != std::string::npos);
  CHECK(svg.find("data-temperature=\"150\" data-value=\"" +
                     balcal::app::format_shortest(hot.at(2, 1).stats.toolface_error_deg.std_dev) +
                     "\"",
                 eabc) != std::string::npos);
  // The unavailable results are named, once per temperature.
  CHECK(svg.find("ABC at I = 0.612° at 25 °C: unavailable") != std::string::npos);
  CHECK(svg.find("ABC at I = 0.622° at 150 °C: unavailable") != std::string::npos);
  // A tolerance below the shift keeps the temperatures' sets apart: twice the curves.
  const std::string apart = balcal::app::render_sigma_t_temperature_plot(by_t, 0.001);
  CHECK(curves(apart) == 16);
}
