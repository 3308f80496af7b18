// The temperature part of `balcal design` (src/study/design_temperature.hpp, docs/temperature.md):
// the uncompensated tool against an independent simulate → calibrate → apply chain, the tables
// exact at their grid temperatures on a sensor affine at each temperature, the midpoint error
// against h²/8·C*″·M, the ~1/(n − 1)² decrease, the first-order figure against the exact one,
// and the report (golden text, CSV, JSON, bad input).

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "balcal/balcal.hpp"
#include "balcal/error_model.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"
#include "report/design_plot.hpp"
#include "report/design_report.hpp"
#include "sim/simulate.hpp"
#include "study/design_prediction.hpp"
#include "study/design_temperature.hpp"
#include "study/evaluate.hpp"

using namespace balcal::app;

namespace {

/// The default model with every random term off and no rounding: the deterministic sensor and
/// stand (bias, scale, misalignment and their temperature terms, nonlinearity, base tilt,
/// wobble, encoder).
SensorModel noise_free_model() {
  SensorModel m = default_sensor_model();
  m.noise_uv_rms = 0;
  m.inclination_positioning_noise_deg = 0;
  m.toolface_positioning_noise_deg = 0;
  m.axis_play_deg = 0;
  m.output_decimals = -1;
  return m;
}

/// The default sensor's affine terms and temperature coefficients on an ideal stand: M = K(t)·g
/// + b(t) at every temperature, exactly.
SensorModel affine_thermal_model() {
  const SensorModel d = default_sensor_model();
  SensorModel m = ideal_sensor_model();
  m.scale_error_ppm = d.scale_error_ppm;
  m.bias_mg = d.bias_mg;
  m.misalignment_mrad = d.misalignment_mrad;
  m.scale_tc_ppm = d.scale_tc_ppm;
  m.bias_tc_ug = d.bias_tc_ug;
  m.misalignment_tc_urad_per_c = d.misalignment_tc_urad_per_c;
  m.reference_temperature_c = d.reference_temperature_c;
  m.noise_uv_rms = 0;
  m.output_decimals = -1;
  return m;
}

StudyConfig study_config(const SensorModel& model, std::vector<Method> methods,
                         std::vector<double> inclinations) {
  StudyConfig c;
  c.model = model;
  c.methods = std::move(methods);
  c.plan.set_inclinations_deg = std::move(inclinations);
  c.trials = 0;
  return c;
}

struct Run {
  StudyConfig config;
  StudyLayout layout;
  StudyPrediction prediction;
  TemperatureStudy study;
};

Run run(const StudyConfig& c, const TemperatureStudyConfig& t) {
  Run r{c, build_study_layout(c), {}, {}};
  r.prediction = predict_study(c, r.layout);
  r.study = predict_temperature_study(c, r.layout, r.prediction, t);
  return r;
}

std::size_t temperature_index(const TemperatureStudy& s, double t_c) {
  const auto it = std::find_if(s.temperatures_c.begin(), s.temperatures_c.end(),
                               [&](double v) { return std::abs(v - t_c) < 1e-9; });
  REQUIRE(it != s.temperatures_c.end());
  return static_cast<std::size_t>(it - s.temperatures_c.begin());
}

/// One noise-free simulated session at `temperature_c`, read back as `balcal stats` reads it.
Dataset simulated_session(const SensorModel& model, double temperature_c,
                          const std::vector<double>& sets_deg) {
  SimulationConfig c;
  c.model = model;
  c.plan.temperatures_c = {temperature_c};
  c.plan.set_inclinations_deg = sets_deg;
  std::ostringstream out;
  write_simulation_csv(out, c.model, c.plan, c.seed);
  std::istringstream in(out.str());
  DatasetOptions o;
  o.print_warnings = false;
  return build_dataset(read_turntable_csv(in, "session.csv"), o);
}

/// Sample standard deviation (N − 1) and p-p of a series.
std::pair<double, double> sd_pp(const std::vector<double>& v) {
  double mean = 0;
  for (const double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0;
  for (const double x : v) ss += (x - mean) * (x - mean);
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return {std::sqrt(ss / static_cast<double>(v.size() - 1)), *hi - *lo};
}

/// C*(t) = (K(t) + b(t)·e_zᵀ·sec Ic)⁻¹: the correction exact at every toolface at Ic of the
/// sensor M = K(t)·g + b(t) (docs/correction-table.md), volts → g.
Eigen::Matrix3d exact_correction(const SensorModel& model, double t_c, double ic_deg) {
  const balcal::AffineSensorModel<double> s =
      accelerometer_model(model_at_temperature(model, t_c)).affine();
  const Eigen::Matrix3d a =
      s.K + s.b * Eigen::RowVector3d(0, 0, 1) / std::cos(balcal::deg_to_rad(ic_deg));
  return a.inverse();
}

}  // namespace

TEST_CASE(
    "temperature: the tool calibrated at 25 degC only, against simulate -> calibrate -> "
    "apply",
    "[design_temperature]") {
  const SensorModel model = noise_free_model();
  const std::vector<double> sets{3.006, 0.612};
  const Run r = run(study_config(model, {Method::ABC, Method::EABC, Method::EABC_blend}, sets),
                    TemperatureStudyConfig{25, 150, std::nullopt, {2, 3}, 12.5, 0.1});
  REQUIRE(r.study.single_c == 25);

  // Independently: balcal simulate's noise-free session at 25 °C, calibrated per set by the
  // app's evaluation (as balcal stats), each correction applied to the session at t.
  const Dataset cold = simulated_session(model, 25, sets);
  EvaluationOptions o;
  o.methods = {Method::ABC, Method::EABC, Method::EABC_blend};
  const Evaluation e = evaluate(cold, o);
  for (const double t_c : {25.0, 75.0, 137.5, 150.0}) {
    const Dataset hot = simulated_session(model, t_c, sets);
    for (std::size_t m = 0; m < o.methods.size(); ++m) {
      for (std::size_t k = 0; k < sets.size(); ++k) {
        const MethodSetResult& cal = e.at(m, k);
        REQUIRE(cal.available);
        std::vector<double> dT;
        for (const int i : hot.sets[k].positions) {
          const auto& p = hot.data.positions[static_cast<std::size_t>(i)];
          const auto a = balcal::solve_attitude_deg(cal.correction->apply(p.mean_reading));
          REQUIRE(a.toolface_valid());
          dT.push_back(balcal::toolface_error_deg(a.toolface_deg, p.toolface_deg));
        }
        const auto [sd, pp] = sd_pp(dT);
        const TemperatureCell& cell = r.study.cells[r.layout.cell_index(0, m, k)];
        const TemperaturePoint& pt = cell.curves[0].points[temperature_index(r.study, t_c)];
        INFO(method_name(o.methods[m])
             << " at I = " << sets[k] << " deg, " << t_c << " degC: sigma_T "
             << pt.sigma_T_systematic_deg << " (independent " << sd << "), p-p " << pt.dT_pp_deg
             << " (" << pp << ")");
        CHECK(std::abs(pt.sigma_T_systematic_deg - sd) < 1e-9);
        CHECK(std::abs(pt.dT_pp_deg - pp) < 1e-9);
        // No noise: σ_T is the systematic part alone.
        CHECK(pt.sigma_T_deg == pt.sigma_T_systematic_deg);
        if (t_c == 150.0) CHECK(sd > (k == 0 ? 2.0 : 10.0));  // 2.4° at 3°, 11.1° at 0.6°
      }
    }
  }
  // At the reference temperature the isothermal curve is design's own prediction.
  for (std::size_t i = 0; i < r.layout.cells.size(); ++i) {
    const TemperatureCurve& iso = r.study.cells[i].isothermal;
    CHECK(std::abs(iso.points[temperature_index(r.study, 25)].sigma_T_deg -
                   r.prediction.cells[i].toolface.std_dev_deg) < 1e-12);
  }
}

TEST_CASE(
    "temperature: every table exact at its grid temperatures on a sensor affine at each "
    "temperature",
    "[design_temperature]") {
  const Run r = run(study_config(affine_thermal_model(),
                                 {Method::BC, Method::ABC, Method::EABC, Method::EABC_blend,
                                  Method::EABC_mean, Method::LS},
                                 {5.004, 1.206, 0.612}),
                    TemperatureStudyConfig{25, 150, std::nullopt, {2, 3, 4, 6}, 5, 0.1});
  double largest_between = 0;
  for (const TemperatureCell& cell : r.study.cells) {
    for (const TemperaturePoint& p : cell.isothermal.points)
      CHECK(p.sigma_T_deg < 1e-9);  // calibrated where it is used: exact
    for (std::size_t g = 1; g < cell.curves.size(); ++g) {
      const TemperatureCurve& curve = cell.curves[g];
      for (const double t_c : curve.grid_c)
        CHECK(curve.points[temperature_index(r.study, t_c)].sigma_T_deg < 1e-9);
      largest_between = std::max(largest_between, curve.points[curve.worst].sigma_T_deg);
    }
  }
  CHECK(largest_between > 0.1);  // and not exact between the grid temperatures
}

TEST_CASE(
    "temperature: a polynomial fit passes through n <= D + 1 points, follows a cubic sensor, and "
    "a too-low degree leaves a floor that more temperatures do not remove",
    "[design_temperature]") {
  // The affine-thermal sensor's bias and scale factor are cubic in temperature, so C*(t) is
  // nearly cubic.
  const StudyConfig c =
      study_config(affine_thermal_model(), {Method::ABC, Method::EABC, Method::LS}, {5.004, 0.612});
  const auto worst = [](const TemperatureCell& cell, std::size_t table) {
    const TemperatureCurve& curve = cell.curves[table + 1];  // [0]: the single temperature
    return curve.points[curve.worst].sigma_T_deg;
  };
  const std::vector<int> grids{2, 3, 4, 8};
  const Run linear = run(c, TemperatureStudyConfig{25, 150, std::nullopt, grids, 5, 0.1, 0});
  const Run quadratic = run(c, TemperatureStudyConfig{25, 150, std::nullopt, grids, 5, 0.1, 2});
  const Run cubic = run(c, TemperatureStudyConfig{25, 150, std::nullopt, grids, 5, 0.1, 3});
  for (std::size_t i = 0; i < cubic.study.cells.size(); ++i) {
    const TemperatureCell& l = linear.study.cells[i];
    const TemperatureCell& q = quadratic.study.cells[i];
    const TemperatureCell& k = cubic.study.cells[i];
    INFO("cell " << i << ": worst sigma_T of 4 and 8 temperatures, linear " << worst(l, 2) << ", "
                 << worst(l, 3) << "; quadratic " << worst(q, 2) << ", " << worst(q, 3)
                 << "; cubic " << worst(k, 2) << ", " << worst(k, 3));
    // Tables of 2, 3 and 4 temperatures take degree 1, 2 and 3: through every point, exact there.
    for (std::size_t g = 0; g < 3; ++g) {
      const TemperatureCurve& curve = k.curves[g + 1];
      for (const double t_c : curve.grid_c)
        CHECK(curve.points[temperature_index(cubic.study, t_c)].sigma_T_deg < 1e-9);
    }
    // Two temperatures: degree 1, the piecewise-linear table.
    CHECK(std::abs(worst(k, 0) - worst(l, 0)) < 1e-9);
    // A cubic through four temperatures: measured 1/200 of the linear table's worst sigma_T.
    CHECK(worst(k, 2) < worst(l, 2) / 50);
    // A quadratic leaves the cubic term: from 4 to 8 temperatures its worst sigma_T falls by a
    // quarter (measured 0.75x), the linear table's by a factor of five (0.20x), below it.
    CHECK(worst(q, 3) > 0.6 * worst(q, 2));
    CHECK(worst(l, 3) < 0.25 * worst(l, 2));
    CHECK(worst(q, 3) > 1.5 * worst(l, 3));
  }
}

TEST_CASE("temperature: the midpoint error is h^2/8 * C*'' * M, and falls as 1/(n - 1)^2",
          "[design_temperature]") {
  const SensorModel model = affine_thermal_model();
  const std::vector<double> sets{5.004, 3.006, 1.206};
  const std::vector<int> counts{2, 3, 4, 5, 6, 8};
  const Run r = run(study_config(model, {Method::ABC, Method::EABC, Method::LS}, sets),
                    TemperatureStudyConfig{25, 150, std::nullopt, counts, 5, 0.1});
  const std::vector<double>& tf = r.layout.toolfaces_deg;
  for (std::size_t m = 0; m < r.config.methods.size(); ++m) {
    for (std::size_t k = 0; k < sets.size(); ++k) {
      const TemperatureCell& cell = r.study.cells[r.layout.cell_index(0, m, k)];
      std::vector<double> worst_mid;  // per table, the largest σ_T over its midpoints
      for (std::size_t g = 1; g < cell.curves.size(); ++g) {
        const TemperatureCurve& curve = cell.curves[g];
        const double h = curve.grid_c[1] - curve.grid_c[0];
        // At every midpoint: δG = h²/8·C*″(t_m)·M, C*″ by central differences of the closed form
        // (step 1 °C), the attitude of C*(t_m)·M + δG.
        for (std::size_t j = 0; j + 1 < curve.grid_c.size(); ++j) {
          const double tm = (curve.grid_c[j] + curve.grid_c[j + 1]) / 2;
          const double ic = sets[k];
          const Eigen::Matrix3d c0 = exact_correction(model, tm, ic);
          const Eigen::Matrix3d c2 =
              exact_correction(model, tm + 1, ic) - 2 * c0 + exact_correction(model, tm - 1, ic);
          const SensorModel at = model_at_temperature(model, tm);
          std::vector<double> dT;
          for (const double t : tf) {
            const TrueAttitude truth = true_attitude(at, ic, t, TurntableDeviation{});
            const Eigen::Vector3d M = sensor_output_v(at, truth.gravity_g);
            const Eigen::Vector3d G = c0 * M + h * h / 8 * c2 * M;
            dT.push_back(balcal::toolface_error_deg(balcal::solve_attitude_deg(G).toolface_deg, t));
          }
          const double predicted = sd_pp(dT).first;
          const double measured =
              curve.points[temperature_index(r.study, tm)].sigma_T_systematic_deg;
          INFO(method_name(r.config.methods[m])
               << " at I = " << ic << " deg, " << curve.grid_count << " temperatures, midpoint "
               << tm << " degC: sigma_T " << measured << " deg, h^2/8 C'' M gives " << predicted);
          CHECK(std::abs(measured - predicted) <= 2e-3 * predicted);
        }
        worst_mid.push_back(curve.points[*curve.worst_midpoint].sigma_T_systematic_deg);
      }
      // h = 125 °C/(n − 1): each table's worst midpoint error times (n − 1)² stays within 20 %
      // of the 3-point table's (0.86–1.13 measured: the curvature grows towards 150 °C with the
      // cubic terms, and the hottest midpoint moves towards it as n grows).
      for (std::size_t g = 0; g < counts.size(); ++g) {
        const double n1 = counts[g] - 1;
        const double scaled = worst_mid[g] * n1 * n1 / (worst_mid[1] * 4);
        INFO(method_name(r.config.methods[m])
             << " at I = " << sets[k] << " deg, " << counts[g]
             << " temperatures: worst midpoint sigma_T " << worst_mid[g]
             << ", x (n-1)^2 / 3-point's " << scaled);
        CHECK(scaled > 0.8);
        CHECK(scaled < 1.2);
        if (g > 0) CHECK(worst_mid[g] < worst_mid[g - 1]);
      }
    }
  }
}

TEST_CASE("temperature: the first-order figure, and why the study does not use it",
          "[design_temperature]") {
  // First order: the temperature change as a change ΔM = M(t) − M(25 °C) of every evaluation
  // reading, through ∂T/∂M of the 25 °C calibration at M(25 °C) (error_model.hpp). Against the
  // exact noise-free figure of the study: close, so either would do for the uncompensated tool;
  // the study stays exact because a table's interpolated correction has no linearisation in the
  // error model and the exact path costs the same.
  const SensorModel model = noise_free_model();
  const std::vector<double> sets{5.004, 3.006, 1.206, 0.612};
  const Run r = run(study_config(model, {Method::ABC, Method::EABC, Method::LS}, sets),
                    TemperatureStudyConfig{25, 150, std::nullopt, {2}, 25, 0.1});
  const std::vector<Eigen::Vector3d> cold =
      noise_free_session(model_at_temperature(model, 25), r.layout);
  for (const double t_c : {50.0, 150.0}) {
    const std::vector<Eigen::Vector3d> hot =
        noise_free_session(model_at_temperature(model, t_c), r.layout);
    for (std::size_t i = 0; i < r.layout.cells.size(); ++i) {
      const StudyCell& cell = r.layout.cells[i];
      const StudyCalibration& cal = r.layout.calibrations[cell.calibration];
      std::vector<Eigen::Vector3d> s;
      for (const int p : cal.session_positions) s.push_back(cold[static_cast<std::size_t>(p)]);
      const auto lin =
          balcal::linearize_design<double>(cal.design, std::span<const Eigen::Vector3d>(s));
      REQUIRE(lin.ok());
      std::vector<double> dT;
      for (std::size_t p = 0; p < r.layout.toolfaces_deg.size(); ++p) {
        const auto index = static_cast<std::size_t>(cell.sweep_begin) + p;
        const auto a = lin.sensitivity->attitude_sensitivity(cold[index]);
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        const double dM = a.evaluation.row(1) * (hot[index] - cold[index]);
        dT.push_back(balcal::toolface_error_deg(a.solved.toolface_deg, r.layout.toolfaces_deg[p]) +
                     balcal::rad_to_deg(dM));
      }
      const auto [first_order, first_order_pp] = sd_pp(dT);
      const TemperaturePoint& exact =
          r.study.cells[i].curves[0].points[temperature_index(r.study, t_c)];
      const double ratio = first_order / exact.sigma_T_systematic_deg;
      const double ratio_pp = first_order_pp / exact.dT_pp_deg;
      const double inclination = sets[cell.set];
      INFO(method_name(r.config.methods[cell.method])
           << " at I = " << inclination << " deg, " << t_c << " degC: exact sigma_T "
           << exact.sigma_T_systematic_deg << " deg, first order x" << ratio << "; exact dT p-p "
           << exact.dT_pp_deg << " deg, first order x" << ratio_pp);
      // Measured: σ_T within 0.32 % at 50 °C and 0.89 % at 150 °C (the scale factors' 2 % change
      // enters to second order), dT p-p within 1.0 % and 1.6 % (docs/temperature.md).
      const double bound = t_c == 50.0 ? 0.004 : 0.01;
      const double bound_pp = t_c == 50.0 ? 0.011 : 0.017;
      CHECK(std::abs(ratio - 1) < bound);
      CHECK(std::abs(ratio_pp - 1) < bound_pp);
    }
  }
}

TEST_CASE("temperature: the design report's table (golden), CSV, JSON and bad input",
          "[design_temperature][cli]") {
  StudyConfig c;
  c.methods = {Method::ABC, Method::EABC};
  c.plan.set_inclinations_deg = {1, 3};
  c.trials = 0;
  TemperatureStudyConfig t;
  t.grid_counts = {2, 3, 4};
  t.step_c = 12.5;
  const DesignStudy s = run_design_study(c, "default model (docs/simulator.md)", t);

  // balcal design --trials 0 --methods ABC,EABC --inclinations 1,3 --temperature-range 25:150
  //   --temperature-grids 2:4:1 --temperature-step 12.5, from its "Temperature:" line on.
  std::ostringstream text;
  write_design_report(text, s, ReportFormat::text);
  const std::string report = text.str();
  const std::size_t begin = report.find("Temperature: ");
  REQUIRE(begin != std::string::npos);
  std::ifstream golden(std::string(BALCAL_SOURCE_DIR) + "/tests/golden/design_temperature.txt");
  REQUIRE(golden);
  std::ostringstream g;
  g << golden.rdbuf();
  CHECK(report.substr(begin) == g.str());

  // Without the temperature study the report has no temperature section.
  std::ostringstream plain;
  write_design_report(plain, run_design_study(c, "default model (docs/simulator.md)"),
                      ReportFormat::text);
  CHECK(plain.str() == report.substr(0, begin));

  std::ostringstream csv;
  write_design_report(csv, s, ReportFormat::csv);
  const std::string rows = csv.str();
  CHECK(rows.rfind("protocol,method,calibration_inclination_deg,inclination_deg,"
                   "calibration_temperatures,calibration_temperatures_c,isothermal_sigma_T_deg,",
                   0) == 0);
  // One row per cell (2 methods × 2 inclinations) and calibration (25 °C only, 2, 3, 4): 16.
  CHECK(std::count(rows.begin(), rows.end(), '\n') == 1 + 16);
  CHECK(rows.find("per-set,EABC,1,1,4,25;66.66666666666666;108.33333333333333;150,") !=
        std::string::npos);

  // The figure: one series per curve (isothermal, 25 °C only, 2, 3, 4), the grids' dots.
  const std::string svg = render_temperature_plot(s);
  CHECK(svg.rfind("<?xml", 0) == 0);
  std::size_t series = 0;
  for (std::size_t at = svg.find("<g class=\"series\""); at != std::string::npos;
       at = svg.find("<g class=\"series\"", at + 1))
    ++series;
  CHECK(series == 5);
  CHECK(svg.find("data-method=\"ABC\" data-calibration-temperatures=\"4\"") != std::string::npos);
  CHECK(render_temperature_plot(run_design_study(c, "default model")).empty());

  std::ostringstream json;
  write_design_report(json, s, ReportFormat::json);
  CHECK(json.str().find("\"temperature\": {") != std::string::npos);
  CHECK(json.str().find("\"kind\": \"isothermal\"") != std::string::npos);

  const auto bad = [](TemperatureStudyConfig x, const std::string& option) {
    try {
      validate_temperature_study(x);
      FAIL("no error for " << option);
    } catch (const InputError& e) {
      CHECK(e.file() == option);
    }
  };
  TemperatureStudyConfig x;
  x.low_c = 150;
  x.high_c = 25;
  bad(x, "low_c:high_c");
  x = {};
  x.high_c = 400;
  bad(x, "low_c:high_c");
  x = {};
  x.single_c = -100;
  bad(x, "single_c");
  x = {};
  x.grid_counts = {1};
  bad(x, "grid_counts");
  x = {};
  x.grid_counts = {13};
  bad(x, "grid_counts");
  x = {};
  x.step_c = 0;
  bad(x, "step_c");
  x = {};
  x.step_c = 0.01;
  bad(x, "step_c");
  x = {};
  x.tolerance = -0.1;
  bad(x, "tolerance");
}
