// The Monte Carlo engine (src/study/monte_carlo.hpp), the analytic prediction beside it
// (src/study/design_prediction.hpp) and what `balcal design` prints (src/report/design_report.hpp,
// src/report/design_plot.hpp).

#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include "balcal/batch.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"
#include "report/design_plot.hpp"
#include "report/design_report.hpp"
#include "sim/simulate.hpp"
#include "study/design_prediction.hpp"
#include "study/evaluate.hpp"
#include "study/monte_carlo.hpp"

using namespace balcal::app;

namespace {

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool same_statistic(const TrialStatistic& a, const TrialStatistic& b) {
  return a.count == b.count && same_bits(a.mean, b.mean) && same_bits(a.mean_se, b.mean_se) &&
         same_bits(a.std_dev, b.std_dev) && same_bits(a.rms, b.rms) &&
         same_bits(a.rms_se, b.rms_se) && same_bits(a.min, b.min) && same_bits(a.max, b.max);
}

bool same_cell(const MonteCarloCell& a, const MonteCarloCell& b) {
  return a.trials == b.trials && a.failed_calibrations == b.failed_calibrations &&
         same_statistic(a.dI_aver, b.dI_aver) && same_statistic(a.dI_pp, b.dI_pp) &&
         same_statistic(a.sigma_I, b.sigma_I) && same_statistic(a.dT_aver, b.dT_aver) &&
         same_statistic(a.dT_pp, b.dT_pp) && same_statistic(a.sigma_T, b.sigma_T) &&
         same_statistic(a.dT_max_abs, b.dT_max_abs);
}

bool same_result(const MonteCarloResult& a, const MonteCarloResult& b) {
  if (a.cells.size() != b.cells.size()) return false;
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    if (!same_cell(a.cells[i], b.cells[i])) return false;
  }
  return true;
}

/// A small study: two inclinations, two protocols (per set and a fixed Ic that is not evaluated),
/// four methods; 200 trials = three full chunks and a partial one.
StudyConfig small_config() {
  StudyConfig c;
  c.plan.set_inclinations_deg = {3.006, 1.206};
  c.methods = {Method::TC, Method::ABC, Method::EABC, Method::LS};
  c.calibration_inclinations_deg = {std::nullopt, 2.0};
  c.trials = 200;
  c.seed = 7;
  return c;
}

}  // namespace

TEST_CASE("trial seeds are splitmix64 outputs", "[monte_carlo]") {
  // splitmix64 seeded with 0: first outputs 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4.
  CHECK(trial_seed(0, 0) == 0xe220a8397b1dcdafULL);
  CHECK(trial_seed(0, 1) == 0x6e789e6aa1b965f4ULL);
  CHECK(trial_seed(1, 0) != trial_seed(0, 0));
}

TEST_CASE("Monte Carlo results are bit-identical for 1, 2 and 3 threads", "[monte_carlo]") {
  StudyConfig c = small_config();
  c.threads = 1;
  const MonteCarloResult one = run_monte_carlo(c);
  c.threads = 2;
  const MonteCarloResult two = run_monte_carlo(c);
  c.threads = 3;
  const MonteCarloResult three = run_monte_carlo(c);
  REQUIRE(one.cells.size() == 2 * 4 * 2);
  CHECK(one.cells[0].trials == 200);
  CHECK(two.threads == 2);
  CHECK(three.threads == 3);
  CHECK(same_result(one, two));
  CHECK(same_result(one, three));

  SECTION("same seed, same result; another seed, another") {
    c.threads = 2;
    CHECK(same_result(run_monte_carlo(c), one));
    c.seed = 8;
    CHECK_FALSE(same_result(run_monte_carlo(c), one));
  }
}

TEST_CASE("a per-set trial is balcal simulate followed by balcal stats", "[monte_carlo]") {
  // With either normal generator and either trigonometry the trial is simulate() with those
  // options; with polar and libm (the simulator's defaults) that is `balcal simulate`'s file.
  const NormalMethod normals = GENERATE(NormalMethod::polar, NormalMethod::ziggurat);
  const TrigMethod trig = GENERATE(TrigMethod::libm, TrigMethod::polynomial);
  INFO("normals " << to_string(normals) << ", trig " << to_string(trig));
  StudyConfig c;
  c.model = default_sensor_model();
  c.plan = default_simulation_plan();
  c.methods = all_methods();
  c.trials = 1;
  c.seed = 12345;
  c.normals = normals;
  c.trig = trig;
  const StudyLayout layout = build_study_layout(c);
  // The session is the simulator's plan, position for position.
  const std::vector<NominalPosition> plan = plan_positions(c.plan);
  REQUIRE(layout.positions.size() == plan.size());
  for (std::size_t i = 0; i < plan.size(); ++i) {
    CHECK(layout.positions[i].inclination_deg == plan[i].inclination_deg);
    CHECK(layout.positions[i].toolface_deg == plan[i].toolface_deg);
  }
  // Its readings are those of simulate() with the trial's seed, averaged per position.
  const std::vector<Eigen::Vector3d> session = simulate_session(c, layout, 0);
  const std::vector<SimulatedReading> rows =
      simulate(c.model, c.plan, trial_seed(c.seed, 0), {normals, trig});
  const int n = c.plan.readings_per_position;
  for (std::size_t i = 0; i < session.size(); ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int r = 0; r < n; ++r)
      sum += rows[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(r)].reading_v;
    REQUIRE((session[i] - sum / n).norm() == 0.0);
  }

  // And its statistics are the app's evaluation of that file.
  std::stringstream csv;
  if (normals == NormalMethod::polar && trig == TrigMethod::libm) {
    write_simulation_csv(csv, c.model, c.plan, trial_seed(c.seed, 0));
  } else {  // the same rows, shortest round-trip text
    csv << "inclination_deg,toolface_deg,ax,ay,az\n";
    for (const SimulatedReading& row : rows) {
      csv << fmt::format("{},{},{},{},{}\n", row.nominal.inclination_deg, row.nominal.toolface_deg,
                         row.reading_v.x(), row.reading_v.y(), row.reading_v.z());
    }
  }
  const Dataset dataset = build_dataset(read_turntable_csv(csv, "trial.csv"), {});
  EvaluationOptions options;
  options.methods = c.methods;
  const Evaluation ev = evaluate(dataset, options);
  const MonteCarloResult mc = run_monte_carlo(c, layout);
  for (std::size_t m = 0; m < c.methods.size(); ++m) {
    for (std::size_t s = 0; s < c.plan.set_inclinations_deg.size(); ++s) {
      // The dataset lists sets by decreasing inclination, as the plan does.
      const MethodSetResult& r = ev.at(m, s);
      REQUIRE(r.available);
      REQUIRE(r.set_inclination_deg == Approx(c.plan.set_inclinations_deg[s]).margin(1e-9));
      const MonteCarloCell& cell = mc.cells[layout.cell_index(0, m, s)];
      REQUIRE(cell.trials == 1);
      CHECK(cell.sigma_T.mean == Approx(r.stats.toolface_error_deg.std_dev).margin(1e-10));
      CHECK(cell.dT_pp.mean == Approx(r.stats.toolface_error_deg.peak_to_peak).margin(1e-10));
      CHECK(cell.dT_aver.mean == Approx(r.stats.toolface_error_deg.mean).margin(1e-10));
      CHECK(cell.sigma_I.mean == Approx(r.stats.inclination_error_deg.std_dev).margin(1e-10));
      CHECK(cell.dI_aver.mean == Approx(r.stats.inclination_error_deg.mean).margin(1e-10));
      CHECK(cell.dI_pp.mean == Approx(r.stats.inclination_error_deg.peak_to_peak).margin(1e-10));
    }
  }
}

TEST_CASE("a trial's stages: the core's calibration, the batch solver, ErrorAccumulator",
          "[monte_carlo]") {
  // 28 cells, and 6 (the evaluation accumulates cells four at a time: a remainder of two).
  for (const bool few : {false, true}) {
    StudyConfig c = small_config();
    c.methods = all_methods();
    if (few) {
      c.methods = {Method::TC, Method::ABC, Method::LS};
      c.calibration_inclinations_deg = {std::nullopt};
    }
    CAPTURE(few);
    const StudyLayout layout = build_study_layout(c);
    REQUIRE(layout.cells.size() == (few ? 6u : 28u));
    TrialWorkspace w(layout);
    for (std::uint64_t trial = 0; trial < 3; ++trial) {
      simulate_trial(c, layout, trial, w);
      const std::vector<Eigen::Vector3d> session = simulate_session(c, layout, trial);
      REQUIRE(session.size() == w.readings_x.size());
      for (std::size_t i = 0; i < session.size(); ++i)
        REQUIRE((session[i] - w.reading(i)).norm() == 0.0);
      REQUIRE(calibrate_trial(layout, w) == layout.calibrations.size());
      // Every correction is calibrate()'s of the design, bit for bit: through PreparedDesign, and
      // EABC-blend's and EABC-mean's through their EABC twin (EABC comes first).
      for (std::size_t k = 0; k < layout.calibrations.size(); ++k) {
        const StudyCalibration& cal = layout.calibrations[k];
        INFO("calibration " << k << ": " << method_name(cal.method));
        CHECK((cal.twin >= 0) ==
              (cal.method == Method::EABC_blend || cal.method == Method::EABC_mean));
        std::vector<Eigen::Vector3d> gathered;
        for (const int p : cal.session_positions)
          gathered.push_back(w.reading(static_cast<std::size_t>(p)));
        const auto r = balcal::calibrate<double>(cal.design, gathered);
        REQUIRE(r.ok());
        REQUIRE(w.corrections[k].has_value());
        const balcal::Correction<double>& got = *w.corrections[k];
        const balcal::Correction<double>& want = *r.correction;
        const auto same_matrix = [](const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
          return std::memcmp(a.data(), b.data(), sizeof(double) * 9) == 0;
        };
        CHECK(got.rule() == want.rule());
        CHECK(got.group_count() == want.group_count());
        CHECK(same_matrix(got.matrix(), want.matrix()));
        CHECK(same_bits(got.condition(), want.condition()));
        CHECK(same_bits(got.sector_origin_deg(), want.sector_origin_deg()));
        for (int g = 0; g < want.group_count(); ++g) {
          CHECK(same_matrix(got.group_matrix(g), want.group_matrix(g)));
          CHECK(same_bits(got.group_condition(g), want.group_condition(g)));
          CHECK(same_bits(got.group_relative_det(g), want.group_relative_det(g)));
        }
      }
      // Each instruction set this CPU runs (config.solver; nullptr = the widest).
      for (const BatchSolver* solver : available_batch_solvers()) {
        CAPTURE(solver->name);
        c.solver = solver;
        evaluate_trial(c, layout, w);
        const std::size_t sweep = layout.toolfaces_deg.size();
        for (std::size_t i = 0; i < layout.cells.size(); ++i) {
          const StudyCell& cell = layout.cells[i];
          const balcal::Correction<double>& corr = *w.corrections[cell.calibration];
          const double inclination = c.plan.set_inclinations_deg[cell.set];
          std::vector<double> inc(sweep), tf(sweep);
          std::vector<balcal::AttitudeStatus> st(sweep);
          // The session's readings, equal to w's (checked above).
          const std::span<const Eigen::Vector3d> m(session.data() + cell.sweep_begin, sweep);
          (void)solver->solve(corr, m, {inc, tf, st});
          balcal::ErrorAccumulator<double> batch, scalar;
          for (std::size_t t = 0; t < sweep; ++t) {
            batch.add(inclination, layout.toolfaces_deg[t], {inc[t], tf[t], st[t]});
            scalar.add(inclination, layout.toolfaces_deg[t],
                       balcal::solve_attitude_deg<double>(corr.apply(m[t])));
          }
          // The engine's statistics are ErrorAccumulator's of the batch solve, bit for bit ...
          const balcal::ErrorStats<double> e = batch.result();
          const balcal::ErrorStats<double>& got = w.stats[i];
          for (const auto& [a, b] : {std::pair{got.inclination_error_deg, e.inclination_error_deg},
                                     std::pair{got.toolface_error_deg, e.toolface_error_deg}}) {
            CHECK(a.count == b.count);
            CHECK(same_bits(a.mean, b.mean));
            CHECK(same_bits(a.peak_to_peak, b.peak_to_peak));
            CHECK(same_bits(a.std_dev, b.std_dev));
            CHECK(same_bits(a.rms, b.rms));
            CHECK(same_bits(a.max_abs, b.max_abs));
          }
          CHECK(got.point_count == e.point_count);
          CHECK(got.toolface_undefined_count == e.toolface_undefined_count);
          CHECK(got.rejected_count == e.rejected_count);
          // ... and those of the scalar path within the batch solver's 1e-12°.
          const balcal::ErrorStats<double> r = scalar.result();
          CHECK(got.toolface_error_deg.std_dev ==
                Approx(r.toolface_error_deg.std_dev).margin(1e-12));
          CHECK(got.toolface_error_deg.mean == Approx(r.toolface_error_deg.mean).margin(1e-12));
          CHECK(got.inclination_error_deg.peak_to_peak ==
                Approx(r.inclination_error_deg.peak_to_peak).margin(1e-12));
        }
      }
    }
  }
}

TEST_CASE("session layout: fixed Ic sweeps, shared sweeps, TC once", "[monte_carlo]") {
  StudyConfig c = small_config();
  c.calibration_inclinations_deg = {std::nullopt, 2.0, 1.206};
  const StudyLayout layout = build_study_layout(c);
  const std::size_t sweep = 73;
  // TC's three, a sweep at Ic = 2 (not evaluated), the two evaluated sweeps; Ic = 1.206 shares one.
  REQUIRE(layout.positions.size() == 3 + 3 * sweep);
  CHECK(layout.positions[3].inclination_deg == 2.0);
  CHECK(layout.positions[3 + sweep].inclination_deg == 3.006);
  // TC: one calibration for every cell.
  std::size_t tc = 0;
  for (const StudyCalibration& k : layout.calibrations) tc += k.method == Method::TC ? 1 : 0;
  CHECK(tc == 1);
  // ABC at Ic = 1.206 for the set at 3.006 uses the 1.206 sweep's readings at 45°, 135°, ...
  const StudyCell& cell = layout.cells[layout.cell_index(2, 1, 0)];
  const StudyCalibration& abc = layout.calibrations[cell.calibration];
  CHECK(abc.calibration_inclination_deg == 1.206);
  REQUIRE(abc.session_positions.size() == 4);
  CHECK(layout.positions[static_cast<std::size_t>(abc.session_positions[0])].inclination_deg ==
        1.206);
  CHECK(layout.positions[static_cast<std::size_t>(abc.session_positions[0])].toolface_deg == 45.0);

  SECTION("design positions off the sweep grid are recorded after the sweeps") {
    c.plan.toolface_step_deg = 10;  // 15°, 45°, ... are not on a 10° grid
    c.calibration_inclinations_deg = {std::nullopt};
    const StudyLayout l = build_study_layout(c);
    CHECK(l.positions.size() > 3 + 2 * 37);
    const StudyCalibration& ls = l.calibrations[l.cells[l.cell_index(0, 3, 0)].calibration];
    for (const int i : ls.session_positions) CHECK(i >= 3 + 2 * 37);
    StudyConfig few = c;
    few.trials = 64;
    const MonteCarloResult r = run_monte_carlo(few, l);
    CHECK(r.cells[l.cell_index(0, 3, 0)].trials == 64);
  }
}

TEST_CASE("Monte Carlo agrees with the prediction within 3 standard errors", "[monte_carlo]") {
  const NormalMethod normals = GENERATE(NormalMethod::ziggurat, NormalMethod::polar);
  INFO("normals " << to_string(normals));
  StudyConfig c;
  c.normals = normals;
  c.model = default_sensor_model();
  c.plan.set_inclinations_deg = {1.206};
  c.methods = {Method::TC, Method::ABC, Method::EABC_mean, Method::EABC, Method::LS};
  c.calibration_inclinations_deg = {std::nullopt, 3.006};
  c.trials = 1500;
  c.seed = 99;
  const StudyLayout layout = build_study_layout(c);
  const StudyPrediction pred = predict_study(c, layout);
  const MonteCarloResult mc = run_monte_carlo(c, layout);
  for (std::size_t i = 0; i < layout.cells.size(); ++i) {
    const CellForecast& p = pred.cells[i];
    const MonteCarloCell& m = mc.cells[i];
    INFO("cell " << i << " method " << method_name(c.methods[layout.cells[i].method])
                 << " protocol " << layout.cells[i].protocol);
    CHECK(p.toolface.count == 73);
    CHECK(std::abs(m.sigma_T.rms - p.toolface.std_dev_deg) < 3 * m.sigma_T.rms_se);
    CHECK(std::abs(m.sigma_I.rms - p.inclination.std_dev_deg) < 3 * m.sigma_I.rms_se);
    CHECK(std::abs(m.dT_aver.mean - p.toolface.systematic_mean_deg) < 3 * m.dT_aver.mean_se + 1e-6);
    CHECK(std::abs(m.dI_aver.mean - p.inclination.systematic_mean_deg) <
          3 * m.dI_aver.mean_se + 1e-6);
    // The run-to-run σ of the sweep mean: its standard error is about σ/√(2N).
    const double se_sd = m.dT_aver.std_dev / std::sqrt(2.0 * static_cast<double>(m.trials));
    CHECK(std::abs(m.dT_aver.std_dev - p.toolface.mean_sigma_deg) < 3 * se_sd + 1e-6);
  }
}

TEST_CASE("with every error term off every error is zero", "[monte_carlo]") {
  StudyConfig c;
  c.model = ideal_sensor_model();
  c.model.output_decimals = -1;
  c.plan.set_inclinations_deg = {2.0, 0.5};
  c.methods = all_methods();
  c.calibration_inclinations_deg = {std::nullopt, 1.0};
  c.trials = 70;
  const StudyLayout layout = build_study_layout(c);
  const StudyPrediction pred = predict_study(c, layout);
  const MonteCarloResult mc = run_monte_carlo(c, layout);
  for (std::size_t i = 0; i < layout.cells.size(); ++i) {
    const MonteCarloCell& m = mc.cells[i];
    const CellForecast& p = pred.cells[i];
    CHECK(m.trials == 70);
    CHECK(m.failed_calibrations == 0);
    for (const TrialStatistic* t :
         {&m.sigma_T, &m.dT_pp, &m.dT_aver, &m.sigma_I, &m.dI_pp, &m.dI_aver, &m.dT_max_abs}) {
      CHECK(std::abs(t->mean) < 1e-9);
      CHECK(t->std_dev < 1e-9);
    }
    CHECK(std::abs(p.toolface.std_dev_deg) < 1e-9);
    CHECK(std::abs(p.toolface.systematic_mean_deg) < 1e-9);
    CHECK(std::abs(p.inclination.std_dev_deg) < 1e-9);
  }
}

TEST_CASE("no trials: the prediction alone", "[monte_carlo]") {
  StudyConfig c = small_config();
  c.trials = 0;
  const DesignStudy s = run_design_study(c, "test");
  CHECK_FALSE(s.monte_carlo.has_value());
  CHECK(s.prediction.cells.size() == s.layout.cells.size());
  const MonteCarloResult r = run_monte_carlo(c, s.layout);
  for (const MonteCarloCell& cell : r.cells) CHECK(cell.trials == 0);
}

TEST_CASE("analytic ingredients: affine sensor, rounding, design determinants", "[monte_carlo]") {
  SensorModel m = default_sensor_model();
  m.quadratic_ug_per_g2 = {0, 0, 0};
  m.cross_axis_ug_per_g2 = {};
  const auto sensor = accelerometer_model(m).affine();
  for (const Eigen::Vector3d& g :
       {Eigen::Vector3d(0.3, -0.2, 0.93), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 0)}) {
    CHECK((sensor.reading(g) - sensor_output_v(m, g)).norm() < 1e-14);
  }
  const double q = 1e-5;
  CHECK(rounding_variance(q, 0, 4) == Approx(q * q / 12));       // identical readings round alike
  CHECK(rounding_variance(q, 10 * q, 4) == Approx(q * q / 48));  // independent once σ ≫ q
  CHECK(rounding_variance(0, 1e-4, 4) == 0);
  CHECK(rounding_variance(q, q / 2, 1) == Approx(q * q / 12));

  // |det W| of the paper: ABC 2·sin²Ic·cos Ic, EABC k₅·sin²Ic·cos Ic per quadrant.
  StudyConfig c;
  c.plan.set_inclinations_deg = {0.612};
  c.methods = {Method::ABC, Method::EABC_mean, Method::LS};
  c.trials = 0;
  const StudyLayout layout = build_study_layout(c);
  const StudyPrediction p = predict_study(c, layout);
  const double si = std::sin(0.612 * std::numbers::pi / 180);
  const double ci = std::cos(0.612 * std::numbers::pi / 180);
  const double k5 = 1 - std::cos(std::numbers::pi / 6);
  REQUIRE(p.calibrations.size() == 3);
  REQUIRE(p.calibrations[0].groups.size() == 4);
  for (const GroupGeometry& g : p.calibrations[0].groups)
    CHECK(g.det_w == Approx(2 * si * si * ci).epsilon(1e-9));
  REQUIRE(p.calibrations[1].groups.size() == 4);
  for (const GroupGeometry& g : p.calibrations[1].groups) {
    CHECK(g.det_w == Approx(k5 * si * si * ci).epsilon(1e-9));
    CHECK(g.condition == Approx(1450).margin(40));  // 1426 / 1478 (docs/simulator.md: 1482 ideal)
  }
  CHECK(p.calibrations[2].groups.empty());
  CHECK(p.calibrations[2].condition > 1);
}

TEST_CASE("bad study input is an InputError", "[monte_carlo]") {
  StudyConfig c = small_config();
  c.plan.set_inclinations_deg = {0.0};
  CHECK_THROWS_AS(validate_study(c), InputError);
  c.plan.set_inclinations_deg = {1.0, 1.0};
  CHECK_THROWS_AS(validate_study(c), InputError);
  c.plan.set_inclinations_deg = {};
  CHECK_THROWS_AS(validate_study(c), InputError);
  c = small_config();
  c.calibration_inclinations_deg = {180.0};
  CHECK_THROWS_AS(validate_study(c), InputError);
  c.calibration_inclinations_deg = {std::nullopt, std::nullopt};
  CHECK_THROWS_AS(validate_study(c), InputError);
  c = small_config();
  c.methods = {};
  CHECK_THROWS_AS(validate_study(c), InputError);
  c = small_config();
  c.model.noise_uv_rms = -1;
  CHECK_THROWS_AS(validate_study(c), InputError);
  c = small_config();
  c.trials = max_monte_carlo_trials + 1;
  CHECK_THROWS_AS(validate_study(c), InputError);
  c = small_config();
  c.plan.toolface_stop_deg = 0;  // one toolface
  CHECK_THROWS_AS(validate_study(c), InputError);
  // A design that cannot calibrate (a balance design at Ic = 90°: the z components vanish).
  c = small_config();
  c.model = ideal_sensor_model();
  c.calibration_inclinations_deg = {90.0};
  const StudyLayout layout = build_study_layout(c);
  CHECK_THROWS_AS(predict_study(c, layout), InputError);
}

TEST_CASE("protocol labels of balcal design", "[monte_carlo][cli]") {
  CHECK(protocol_label(std::nullopt) == "per-set");
  CHECK(protocol_label(1.2064) == "1.206");
}

TEST_CASE("design reports and plot", "[monte_carlo][cli]") {
  StudyConfig c = small_config();
  c.trials = 64;
  const DesignStudy s = run_design_study(c, "small model");
  const auto render = [&](ReportFormat f) {
    std::ostringstream out;
    write_design_report(out, s, f);
    return out.str();
  };
  const std::string text = render(ReportFormat::text);
  CHECK(text.find("64 trials, seed 7, ziggurat normal deviates, polynomial trigonometry") !=
        std::string::npos);
  CHECK(render(ReportFormat::json).find("\"normals\": \"ziggurat\"") != std::string::npos);
  CHECK(render(ReportFormat::json).find("\"trig\": \"polynomial\"") != std::string::npos);
  CHECK(text.find("σ_T pred (°)") != std::string::npos);
  CHECK(text.find("σ_T MC rms (°)") != std::string::npos);
  CHECK(text.find("dT_p-p MC (°)") != std::string::npos);
  CHECK(text.find("|det W_g| (g³)") != std::string::npos);
  CHECK(text.find("calibration at Ic = 2.000°") != std::string::npos);
  CHECK(text.find(" nan") == std::string::npos);  // ("determinant" has a "nan")
  CHECK(text.find(" inf") == std::string::npos);
  const std::string md = render(ReportFormat::md);
  CHECK(md.find("| method | I (°) |") != std::string::npos);

  const std::string csv = render(ReportFormat::csv);
  std::istringstream lines(csv);
  std::string header;
  std::getline(lines, header);
  CHECK(header.rfind("protocol,method,calibration_inclination_deg,inclination_deg,", 0) == 0);
  const auto columns = std::count(header.begin(), header.end(), ',');
  int rows = 0;
  for (std::string line; std::getline(lines, line);) {
    ++rows;
    CHECK(std::count(line.begin(), line.end(), ',') == columns);
  }
  CHECK(rows == 2 * 4 * 2);

  const std::string json = render(ReportFormat::json);
  CHECK(json.find("\"command\": \"design\"") != std::string::npos);
  CHECK(json.find("\"sigma_T\"") != std::string::npos);
  CHECK(json.find("\"designs\"") != std::string::npos);

  // Deterministic for any thread count.
  StudyConfig c1 = c;
  c1.threads = 1;
  std::ostringstream again;
  write_design_report(again, run_design_study(c1, "small model"), ReportFormat::csv);
  CHECK(again.str() == csv);

  const std::string svg = render_design_plot(s);
  CHECK(svg.rfind("<?xml", 0) == 0);
  std::size_t series = 0;
  for (std::size_t at = svg.find("class=\"series\""); at != std::string::npos;
       at = svg.find("class=\"series\"", at + 1)) {
    ++series;
  }
  CHECK(series == 2 * 4 * 2);  // protocols × methods × (predicted, monte-carlo)
  CHECK(svg.find("data-method=\"EABC\" data-protocol=\"2.000\" data-kind=\"monte-carlo\"") !=
        std::string::npos);
  CHECK(svg.find("nan") == std::string::npos);

  const auto best = best_method(s, 0, 1, true);
  REQUIRE(best.has_value());
  CHECK(c.methods[*best] != Method::TC);
}
