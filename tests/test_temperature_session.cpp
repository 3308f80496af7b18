// Held-out sessions over temperature (issue 15): a TemperatureTable calibrated from simulated
// sessions at a few temperatures (balcal simulate's default model, docs/simulator.md), evaluated on
// a session of another seed at temperatures and inclinations between the grid's, against the tool
// calibrated at 25 °C only. The figures are in docs/correction-table.md ("What an uncompensated
// tool loses").

#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "io/dataset.hpp"
#include "io/turntable_csv.hpp"
#include "sim/simulate.hpp"
#include "study/evaluate.hpp"

namespace {

using balcal::app::Dataset;
using balcal::app::SimulationConfig;

/// One simulated session (one temperature, one file), read back as `balcal stats` reads it.
Dataset session(double temperature_c, std::uint64_t seed, const std::vector<double>& sets_deg) {
  SimulationConfig c;
  c.seed = seed;
  c.plan.temperatures_c = {temperature_c};
  c.plan.set_inclinations_deg = sets_deg;
  std::ostringstream out;
  balcal::app::write_simulation_csv(out, c.model, c.plan, c.seed);
  std::istringstream in(out.str());
  balcal::app::DatasetOptions o;
  o.print_warnings = false;
  Dataset d = balcal::app::build_dataset(balcal::app::read_turntable_csv(in, "session.csv"), o);
  REQUIRE(d.warnings.empty());
  return d;
}

const std::vector<double> kCalibrationSets{5.004, 3.006, 1.998, 1.206, 0.612};
const std::vector<double> kHeldOutSets{4.0, 2.5, 1.6, 0.9};

using Table = balcal::TemperatureTable<double, 6, 6>;

/// EABC calibrated per set of each session, filed under the session's temperature.
Table calibrated_table(const std::vector<double>& temperatures_c) {
  Table t;
  for (const double tc : temperatures_c) {
    const Dataset d = session(tc, 1000 + static_cast<std::uint64_t>(tc), kCalibrationSets);
    balcal::app::EvaluationOptions o;
    o.methods = {balcal::app::Method::EABC};
    const balcal::app::Evaluation e = balcal::app::evaluate(d, o);
    for (std::size_t s = 0; s < d.sets.size(); ++s) {
      const auto& r = e.at(0, s);
      REQUIRE(r.available);
      REQUIRE(t.add(tc, r.set_inclination_deg, *r.correction) ==
              balcal::TemperatureTableStatus::ok);
    }
  }
  return t;
}

struct Spread {
  double sigma_t = 0;  ///< σ of the toolface error, degrees
  double pp_t = 0;     ///< p-p of the toolface error, degrees
  int points = 0;
  int clamped = 0;  ///< points whose temperature lay outside the table
};

/// σ_T and dT p-p of a held-out session solved through `table` at the recorded temperature
/// (`at_c` < 0), or at the fixed temperature `at_c` (the tool that knows one calibration only).
Spread held_out(const Table& table, const Dataset& d, double at_c = -1) {
  double sum = 0;
  double sum2 = 0;
  double lo = 1e9;
  double hi = -1e9;
  Spread s;
  for (const auto& set : d.sets) {
    for (const int i : set.positions) {
      const auto& p = d.data.positions[static_cast<std::size_t>(i)];
      const double t = at_c < 0 ? p.mean_temperature_c : at_c;
      const auto a = balcal::solve(table, p.mean_reading, t);
      REQUIRE(a.status == balcal::AttitudeStatus::ok);
      s.clamped += a.temperature_range != balcal::TemperatureRange::inside ? 1 : 0;
      const double e = balcal::toolface_error_deg(a.toolface_deg, p.toolface_deg);
      sum += e;
      sum2 += e * e;
      lo = std::min(lo, e);
      hi = std::max(hi, e);
      ++s.points;
    }
  }
  const double mean = sum / s.points;
  s.sigma_t = std::sqrt(std::max(0.0, sum2 / s.points - mean * mean));
  s.pp_t = hi - lo;
  return s;
}

}  // namespace

TEST_CASE("held out: the temperature table against the tool calibrated at 25 degC only",
          "[temperature_session]") {
  const Table four = calibrated_table({25, 75, 125, 150});
  const Table two = calibrated_table({25, 150});
  REQUIRE(four.size() == 4);
  REQUIRE(four.row(0).size() == 5);
  for (const double t_c : {25.0, 50.0, 100.0, 137.5, 150.0}) {
    const Dataset d = session(t_c, 77, kHeldOutSets);
    const Spread uncompensated = held_out(four, d, 25.0);
    const Spread table4 = held_out(four, d);
    const Spread table2 = held_out(two, d);
    INFO(t_c << " degC: sigma_T / dT p-p (deg): 25 degC only " << uncompensated.sigma_t << " / "
             << uncompensated.pp_t << ", table of 2 temperatures " << table2.sigma_t << " / "
             << table2.pp_t << ", table of 4 " << table4.sigma_t << " / " << table4.pp_t << " ("
             << table4.points << " positions)");
    CHECK(table4.points == 4 * 73);
    CHECK(table4.clamped == 0);
    if (t_c == 25.0) {
      // At the calibration temperature the table is the 25 °C calibration.
      CHECK(table4.sigma_t == uncompensated.sigma_t);
      CHECK(table2.sigma_t == uncompensated.sigma_t);
      continue;
    }
    // Away from it the uncompensated tool is far worse; the table keeps the 25 °C accuracy
    // (noise-limited: σ_T ≈ 0.05–0.1° on these sets) and more temperatures help between them.
    CHECK(uncompensated.sigma_t > 5 * table4.sigma_t);
    CHECK(table4.sigma_t <= table2.sigma_t * 1.05);
    CHECK(table4.sigma_t < 0.2);
  }
}
