// The turntable simulator (src/sim/simulate.hpp, apps/cmd_simulate.cpp, docs/simulator.md).

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "balcal/balcal.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"
#include "sim/model_file.hpp"
#include "sim/simulate.hpp"
#include "study/evaluate.hpp"

// The command itself is compiled into this test (apps/*.cpp belong to the executable, not to a
// library the tests link): the CLI is exercised in-process through CLI11.
#include "../apps/cmd_simulate.cpp"

namespace {

using balcal::app::InputError;
using balcal::app::SensorModel;
using balcal::app::SimulationConfig;
using balcal::app::SimulationPlan;

std::string csv_text(const SimulationConfig& c) {
  std::ostringstream out;
  balcal::app::write_simulation_csv(out, c.model, c.plan, c.seed);
  return out.str();
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

/// The data rows of a CSV text, split at commas.
std::vector<std::vector<std::string>> data_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  bool header_seen = false;
  for (const std::string& line : lines_of(text)) {
    if (line.empty() || line.front() == '#') continue;
    if (!header_seen) {
      header_seen = true;
      CHECK(line == "inclination_deg,toolface_deg,ax,ay,az");
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream s(line);
    for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

/// Readings averaged per nominal position, as the paper does (4 per position).
struct Averaged {
  std::map<std::pair<double, double>, std::pair<Eigen::Vector3d, int>> sums;
  std::vector<std::pair<double, double>> order;

  explicit Averaged(const std::vector<balcal::app::SimulatedReading>& rows) {
    for (const auto& r : rows) {
      const std::pair<double, double> key{r.nominal.inclination_deg, r.nominal.toolface_deg};
      const auto [it, inserted] = sums.try_emplace(key, Eigen::Vector3d::Zero(), 0);
      if (inserted) order.push_back(key);
      it->second.first += r.reading_v;
      ++it->second.second;
    }
  }
  [[nodiscard]] Eigen::Vector3d mean(double i, double t) const {
    const auto& s = sums.at({i, t});
    return s.first / s.second;
  }
};

enum class Method { TC, BC, ABC, EABC_mean, EABC, LS };
constexpr std::array<Method, 6> all_methods{Method::TC,        Method::BC,   Method::ABC,
                                            Method::EABC_mean, Method::EABC, Method::LS};

const char* name_of(Method m) {
  switch (m) {
    case Method::TC: return "TC";
    case Method::BC: return "BC";
    case Method::ABC: return "ABC";
    case Method::EABC_mean: return "EABC-mean";
    case Method::EABC: return "EABC";
    case Method::LS: return "LS";
  }
  return "?";
}

/// The paper's protocol on one set: TC from its three positions, the balance methods from the
/// set's own positions at the design toolfaces (Ic = the set's inclination); every position of
/// the set corrected and solved; the paper's statistics.
balcal::ErrorStats<double> evaluate_set(const Averaged& data, Method m, double set_deg) {
  balcal::Design<double> d;
  switch (m) {
    case Method::TC: d = balcal::tc_design<double>(); break;
    case Method::BC: d = balcal::bc_design(set_deg); break;
    case Method::ABC: d = balcal::abc_design(set_deg); break;
    case Method::EABC_mean: d = balcal::eabc_mean_design(set_deg); break;
    case Method::EABC: d = balcal::eabc_design(set_deg); break;
    case Method::LS: d = balcal::ls_design(set_deg); break;
  }
  std::vector<balcal::Vector3<double>> readings;
  for (const auto& p : d.position_span())
    readings.push_back(data.mean(p.inclination_deg, p.toolface_deg));
  const balcal::CalibrationResult<double> cal = balcal::calibrate<double>(d, readings);
  REQUIRE(cal.ok());
  balcal::ErrorAccumulator<double> acc;
  for (const auto& [i, t] : data.order) {
    if (i != set_deg) continue;
    acc.add(i, t, balcal::solve_attitude_deg<double>(cal.correction->apply(data.mean(i, t))));
  }
  return acc.result();
}

double max_abs_error(const balcal::ErrorStats<double>& s, bool toolface) {
  const auto& series = toolface ? s.toolface_error_deg : s.inclination_error_deg;
  return series.max_abs;
}

/// What the 5-decimal rounding alone can do to the inclination: 1.5e-6 rad (see below).
const double raw_inclination_deg = balcal::rad_to_deg(1.5e-6);

/// Every error term off: an ideal sensor and turntable. Rounding as given.
SimulationConfig ideal_config(int decimals) {
  SimulationConfig c;
  c.model = balcal::app::ideal_sensor_model();
  c.model.output_decimals = decimals;
  return c;
}

}  // namespace

// --- Random numbers ---------------------------------------------------------------------------

TEST_CASE("Rng: same seed, same sequence; normal deviates are standard normal") {
  balcal::app::Rng a(42);
  balcal::app::Rng b(42);
  balcal::app::Rng c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.next_u64();
    CHECK(x == b.next_u64());
    differs = differs || x != c.next_u64();
  }
  CHECK(differs);

  balcal::app::Rng r(7);
  const int n = 200000;
  double sum = 0;
  double sum2 = 0;
  double sum4 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.normal();
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
  }
  CHECK(std::abs(sum / n) < 0.01);        // mean 0 (σ of the mean 0.0022)
  CHECK(std::abs(sum2 / n - 1) < 0.015);  // variance 1 (σ 0.0032)
  CHECK(std::abs(sum4 / n / ((sum2 / n) * (sum2 / n)) - 3) < 0.1);  // kurtosis 3: normal
  for (int i = 0; i < 1000; ++i) {
    const double u = r.uniform();
    CHECK((u >= 0 && u < 1));
  }
}

TEST_CASE("Rng: the polar method is the default; the ziggurat is another exact normal") {
  balcal::app::Rng a(42);
  balcal::app::Rng b(42, balcal::app::NormalMethod::polar);
  balcal::app::Rng c(42, balcal::app::NormalMethod::ziggurat);
  CHECK(a.normals() == balcal::app::NormalMethod::polar);
  CHECK(c.normals() == balcal::app::NormalMethod::ziggurat);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double z = a.normal();
    CHECK(z == b.normal_polar());
    differs = differs || z != c.normal();
  }
  CHECK(differs);
  CHECK(std::string(balcal::app::to_string(balcal::app::NormalMethod::polar)) == "polar");
  CHECK(std::string(balcal::app::to_string(balcal::app::NormalMethod::ziggurat)) == "ziggurat");
}

TEST_CASE("Rng: ziggurat deviates are standard normal (moments, tails, KS, χ², lag correlation)") {
  // 10⁶ deviates with a fixed seed; every threshold is at least 4 standard errors of the figure
  // (or the 0.1 % point of the test), so a correct generator passes and a biased layer, wedge
  // or tail fails.
  balcal::app::Rng r(20261213, balcal::app::NormalMethod::ziggurat);
  const int n = 1'000'000;
  std::vector<double> z(n);
  for (double& v : z) v = r.normal();
  double sum = 0;
  double sum2 = 0;
  double sum3 = 0;
  double sum4 = 0;
  double lag = 0;
  for (int i = 0; i < n; ++i) {
    const double v = z[static_cast<std::size_t>(i)];
    sum += v;
    sum2 += v * v;
    sum3 += v * v * v;
    sum4 += v * v * v * v;
    if (i > 0) lag += v * z[static_cast<std::size_t>(i - 1)];
  }
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  CHECK(std::abs(mean) < 4 / std::sqrt(double(n)));               // σ 0.001
  CHECK(std::abs(var - 1) < 4 * std::sqrt(2.0 / n));              // σ 0.0014
  CHECK(std::abs(sum3 / n) < 4 * std::sqrt(15.0 / n));            // E z³ = 0, σ √(15/n)
  CHECK(std::abs(sum4 / n - 3) < 4 * std::sqrt(96.0 / n));        // E z⁴ = 3, σ √(96/n)
  CHECK(std::abs(lag / (n - 1)) < 4 / std::sqrt(double(n - 1)));  // no lag-1 correlation

  // Tail fractions P(|z| > t), including beyond R = 3.654 (the tail algorithm) and the wedge
  // region of the top layers (t < 0.5).
  for (const double t : {0.25, 0.5, 1.0, 2.0, 3.0, 3.6541528853610088, 4.0, 4.5}) {
    const double p = std::erfc(t / std::sqrt(2.0));
    long count = 0;
    for (const double v : z) count += std::abs(v) > t ? 1 : 0;
    const double se = std::sqrt(p * (1 - p) / n);
    INFO("t = " << t << ": " << count << " of " << n << ", expected " << p * n);
    CHECK(std::abs(double(count) / n - p) < 4 * se + 1.0 / n);
  }
  long positive = 0;
  for (const double v : z) positive += v > 0 ? 1 : 0;
  CHECK(std::abs(double(positive) / n - 0.5) < 4 * 0.5 / std::sqrt(double(n)));

  // χ² over 200 equiprobable bins of Φ(z): 199 degrees of freedom, 0.1 % point 267.
  const auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  std::vector<long> bins(200, 0);
  for (const double v : z) bins[std::min<std::size_t>(199, std::size_t(phi(v) * 200))] += 1;
  double chi2 = 0;
  for (const long b : bins) chi2 += (double(b) - n / 200.0) * (double(b) - n / 200.0) / (n / 200.0);
  CHECK(chi2 < 267);

  // Kolmogorov–Smirnov: √n·D below 1.95, the 0.1 % point.
  std::sort(z.begin(), z.end());
  double d = 0;
  for (int i = 0; i < n; ++i) {
    const double f = phi(z[static_cast<std::size_t>(i)]);
    d = std::max({d, f - double(i) / n, double(i + 1) / n - f});
  }
  CHECK(std::sqrt(double(n)) * d < 1.95);
}

TEST_CASE("simulate: polar by default; the ziggurat option changes only the random numbers") {
  SimulationConfig c;
  c.plan.set_inclinations_deg = {1.206};
  const auto polar = simulate(c.model, c.plan, c.seed);
  const auto polar2 = simulate(c.model, c.plan, c.seed, {balcal::app::NormalMethod::polar});
  const auto zig = simulate(c.model, c.plan, c.seed, {balcal::app::NormalMethod::ziggurat});
  REQUIRE(polar.size() == zig.size());
  bool differs = false;
  for (std::size_t i = 0; i < polar.size(); ++i) {
    CHECK(polar[i].reading_v == polar2[i].reading_v);
    CHECK(zig[i].nominal.inclination_deg == polar[i].nominal.inclination_deg);
    CHECK(zig[i].nominal.toolface_deg == polar[i].nominal.toolface_deg);
    CHECK((zig[i].reading_v - polar[i].reading_v).norm() < 0.01);  // same model, other noise
    differs = differs || zig[i].reading_v != polar[i].reading_v;
  }
  CHECK(differs);
}

TEST_CASE("simulate: libm trigonometry by default; the polynomial option moves g by 1e-16") {
  using balcal::app::NormalMethod;
  using balcal::app::TrigMethod;
  SimulationConfig c;
  // The default model (every turntable term on) and the plan's sets; several seeds.
  const auto unrounded = [](SensorModel m) {
    m.output_decimals = -1;
    return m;
  };
  double max_relative = 0;
  long readings = 0;
  long rounded_differ = 0;
  for (std::uint64_t seed = c.seed; seed < c.seed + 8; ++seed) {
    const auto libm = simulate(c.model, c.plan, seed);
    const auto libm2 = simulate(c.model, c.plan, seed, {NormalMethod::polar, TrigMethod::libm});
    const auto poly =
        simulate(c.model, c.plan, seed, {NormalMethod::polar, TrigMethod::polynomial});
    // Before the rounding: the same noise, g within a few 1e-16.
    const auto libm_raw = simulate(unrounded(c.model), c.plan, seed);
    const auto poly_raw =
        simulate(unrounded(c.model), c.plan, seed, {NormalMethod::polar, TrigMethod::polynomial});
    REQUIRE(poly.size() == libm.size());
    REQUIRE(poly_raw.size() == libm.size());
    for (std::size_t i = 0; i < libm.size(); ++i) {
      REQUIRE(libm2[i].reading_v == libm[i].reading_v);
      CHECK(poly[i].nominal.inclination_deg == libm[i].nominal.inclination_deg);
      CHECK(poly[i].nominal.toolface_deg == libm[i].nominal.toolface_deg);
      const double relative =
          (poly_raw[i].reading_v - libm_raw[i].reading_v).norm() / libm_raw[i].reading_v.norm();
      max_relative = std::max(max_relative, relative);
      for (int k = 0; k < 3; ++k) rounded_differ += poly[i].reading_v(k) != libm[i].reading_v(k);
      readings += 3;
    }
  }
  // |Δv|/|v| below 1e-15 (measured 3.5e-17 over these seeds: see the warning); a value rounded to 5
  // decimals moves only when the unrounded one is within 1e-15 V of a rounding boundary (10 µV
  // apart): about once in 10⁹ values, so at most one of these 35 328.
  CHECK(max_relative < 1e-15);
  CHECK(rounded_differ <= 1);
  WARN("polynomial vs libm trigonometry: max |dv|/|v| " << max_relative << " over " << readings / 3
                                                        << " readings; " << rounded_differ << " of "
                                                        << readings << " rounded values differ");

  // A session's statistics, per method and set, equal within 1e-12°.
  const auto evaluation = [&c](TrigMethod trig) {
    const auto rows = simulate(c.model, c.plan, c.seed, {NormalMethod::polar, trig});
    std::stringstream csv;
    csv << "inclination_deg,toolface_deg,ax,ay,az\n";
    for (const balcal::app::SimulatedReading& row : rows)
      csv << fmt::format("{},{},{},{},{}\n", row.nominal.inclination_deg, row.nominal.toolface_deg,
                         row.reading_v.x(), row.reading_v.y(), row.reading_v.z());
    balcal::app::EvaluationOptions options;
    return balcal::app::evaluate(
        balcal::app::build_dataset(balcal::app::read_turntable_csv(csv, "session.csv"), {}),
        options);
  };
  const balcal::app::Evaluation a = evaluation(TrigMethod::libm);
  const balcal::app::Evaluation b = evaluation(TrigMethod::polynomial);
  REQUIRE(a.results.size() == b.results.size());
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    CHECK(a.results[i].available == b.results[i].available);
    const auto& x = a.results[i].stats;
    const auto& y = b.results[i].stats;
    CHECK(std::abs(x.toolface_error_deg.mean - y.toolface_error_deg.mean) < 1e-12);
    CHECK(std::abs(x.toolface_error_deg.std_dev - y.toolface_error_deg.std_dev) < 1e-12);
    CHECK(std::abs(x.toolface_error_deg.peak_to_peak - y.toolface_error_deg.peak_to_peak) < 1e-12);
    CHECK(std::abs(x.inclination_error_deg.mean - y.inclination_error_deg.mean) < 1e-12);
    CHECK(std::abs(x.inclination_error_deg.std_dev - y.inclination_error_deg.std_dev) < 1e-12);
    CHECK(std::abs(x.inclination_error_deg.peak_to_peak - y.inclination_error_deg.peak_to_peak) <
          1e-12);
  }
  // Large tilts too (the tilt's polynomial factors up to θ = 45°, the C library's beyond): g
  // within 1e-15 of libm's for wobbles of 10° and bearing play of σ = 20°; and both within 1e-15
  // of an independent formula, Eigen's rotation matrices R_z(T_a)·W·R_y(I_a)·u_base.
  SensorModel big = c.model;
  big.wobble_deg = 10;
  big.axis_play_deg = 20;
  const balcal::app::PreparedModel big_libm(big, TrigMethod::libm);
  const balcal::app::PreparedModel big_poly(big, TrigMethod::polynomial);
  balcal::app::Rng rng(5);
  double max_big = 0;
  double max_independent = 0;
  for (int n = 0; n < 20000; ++n) {
    const double inclination = 180 * rng.uniform();
    const double toolface = 720 * rng.uniform() - 360;
    const auto d = balcal::app::draw_turntable_deviation(big, rng);
    const Eigen::Vector3d a = true_gravity_g(big_libm, inclination, toolface, d);
    const Eigen::Vector3d b = true_gravity_g(big_poly, inclination, toolface, d);
    max_big = std::max(max_big, (a - b).norm());
    const balcal::app::TrueAttitude t = balcal::app::true_attitude(big, inclination, toolface, d);
    const double phase = big.wobble_harmonic * t.axis_toolface_deg + big.wobble_phase_deg;
    const Eigen::Vector3d tilt(
        balcal::deg_to_rad(big.wobble_deg * std::cos(balcal::deg_to_rad(phase)) + d.play_x_deg),
        balcal::deg_to_rad(big.wobble_deg * std::sin(balcal::deg_to_rad(phase)) + d.play_y_deg), 0);
    const Eigen::Vector3d up =
        Eigen::Vector3d(std::tan(balcal::deg_to_rad(big.base_tilt_inclination_deg)),
                        std::tan(balcal::deg_to_rad(big.base_tilt_cross_deg)), 1)
            .normalized();
    const Eigen::Vector3d reference =
        Eigen::AngleAxisd(balcal::deg_to_rad(t.axis_toolface_deg), Eigen::Vector3d::UnitZ()) *
        (Eigen::AngleAxisd(tilt.norm(), tilt.normalized()) *
         (Eigen::AngleAxisd(balcal::deg_to_rad(t.axis_inclination_deg), Eigen::Vector3d::UnitY()) *
          up));
    CHECK((t.gravity_g - a).norm() == 0);
    max_independent = std::max({max_independent, (a - reference).norm(), (b - reference).norm()});
  }
  CHECK(max_big < 1e-15);
  CHECK(max_independent < 1e-15);
  WARN("large tilts: max |dg| from Eigen's rotations " << max_independent);
  WARN("large tilts: max |dg| " << max_big);
  CHECK(std::string(to_string(TrigMethod::libm)) == "libm");
  CHECK(std::string(to_string(TrigMethod::polynomial)) == "polynomial");
}

// --- Determinism and the bundled sample -------------------------------------------------------

TEST_CASE("simulate: same seed gives identical bytes, another seed different readings") {
  SimulationConfig c;
  const std::string first = csv_text(c);
  CHECK(first == csv_text(c));
  SimulationConfig other = c;
  other.seed = c.seed + 1;
  const std::string second = csv_text(other);
  CHECK(first != second);
  // Only the readings and the seed line differ: the nominal columns are the same.
  const auto ra = data_rows(first);
  const auto rb = data_rows(second);
  REQUIRE(ra.size() == rb.size());
  int differing = 0;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    CHECK(ra[i][0] == rb[i][0]);
    CHECK(ra[i][1] == rb[i][1]);
    differing += ra[i][2] != rb[i][2] ? 1 : 0;
  }
  CHECK(differing > static_cast<int>(ra.size()) / 2);
}

TEST_CASE("simulate: the default plan is the paper's test") {
  const SimulationConfig c;
  const auto positions = balcal::app::plan_positions(c.plan);
  REQUIRE(positions.size() == 3 + 5 * 73);
  CHECK(positions[0].inclination_deg == 90);
  CHECK(positions[0].toolface_deg == 0);
  CHECK(positions[1].inclination_deg == 90);
  CHECK(positions[1].toolface_deg == 90);
  CHECK(positions[2].inclination_deg == 0);
  CHECK(positions[3].inclination_deg == 5.004);
  CHECK(positions[3].toolface_deg == 0);
  CHECK(positions[3 + 72].toolface_deg == 360);
  CHECK(positions.back().inclination_deg == 0.612);
  CHECK(positions.back().toolface_deg == 360);

  const auto rows = data_rows(csv_text(c));
  REQUIRE(rows.size() == (3 + 5 * 73) * 4);
  for (const auto& r : rows) {
    REQUIRE(r.size() == 5);
    for (int k = 2; k < 5; ++k) {
      const std::size_t dot = r[k].find('.');
      REQUIRE(dot != std::string::npos);
      CHECK(r[k].size() - dot - 1 == 5);  // 5 decimals
    }
  }
  CHECK(rows[3 * 4][0] == "5.004");  // nominal columns as commanded
  CHECK(rows[3 * 4][1] == "0");
}

TEST_CASE("data/sample_turntable.csv is the default model at the sample seed, byte for byte") {
  const std::string path = std::string(BALCAL_SOURCE_DIR) + "/data/sample_turntable.csv";
  const std::string bundled = read_file(path);
  REQUIRE(!bundled.empty());
  SimulationConfig c;
  REQUIRE(c.seed == balcal::app::sample_seed);
  INFO("regenerate with: balcal simulate -o data/sample_turntable.csv (data/README.md)");
  CHECK(bundled == csv_text(c));
  std::istringstream in(bundled);
  CHECK(balcal::app::read_model_from_csv_header(in, path) == c);
}

// --- Ideal sensor and turntable ---------------------------------------------------------------

TEST_CASE(
    "ideal model: readings are 5·g(I,T) to 5 decimals and every method is exact up to rounding") {
  const SimulationConfig c = ideal_config(5);
  const auto positions = balcal::app::plan_positions(c.plan);
  const auto rows = data_rows(csv_text(c));
  REQUIRE(rows.size() == positions.size() * 4);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& p = positions[i / 4];
    const balcal::Vector3<double> g = balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg);
    for (int k = 0; k < 3; ++k) {
      CHECK(rows[i][2 + k] == fmt::format("{:.5f}", 5 * g(k) + 0.0));
    }
  }

  const Averaged data(balcal::app::simulate(c.model, c.plan, c.seed));
  for (const double set : c.plan.set_inclinations_deg) {
    // Rounding moves each component by at most 0.5e-5 V, i.e. 1e-6 g: the horizontal
    // direction by at most 1.5e-6/sin I rad and the inclination by 1.5e-6 rad, amplified by the
    // calibration (from rounded readings too) by a small factor.
    const double raw_deg = balcal::rad_to_deg(1.5e-6 / std::sin(balcal::deg_to_rad(set)));
    for (const Method m : all_methods) {
      INFO(name_of(m) << " at " << set);
      const auto s = evaluate_set(data, m, set);
      CHECK(s.toolface_error_deg.count == 73);
      const double gain = m == Method::EABC_mean ? 8 : 3;  // measured: up to 4.9 and 1.8
      CHECK(max_abs_error(s, true) < gain * raw_deg);
      CHECK(max_abs_error(s, false) < gain * raw_inclination_deg);
    }
  }
}

TEST_CASE("ideal model without rounding: every method exact to 1e-9 degrees") {
  const SimulationConfig c = ideal_config(-1);
  const Averaged data(balcal::app::simulate(c.model, c.plan, c.seed));
  for (const double set : c.plan.set_inclinations_deg) {
    for (const Method m : all_methods) {
      INFO(name_of(m) << " at " << set);
      const auto s = evaluate_set(data, m, set);
      CHECK(max_abs_error(s, true) < 1e-9);
      CHECK(max_abs_error(s, false) < 1e-9);
    }
  }
}

// --- Bias and scale only ----------------------------------------------------------------------

TEST_CASE("bias and scale only: balance methods exact at the calibration inclination, TC not") {
  for (const int decimals : {-1, 5}) {
    SimulationConfig c = ideal_config(decimals);
    c.model.bias_mg = {1.5, -2.0, 0.8};
    c.model.scale_error_ppm = {500, -300, 200};
    SECTION(decimals < 0 ? "unrounded" : "rounded to 5 decimals") {
      const Averaged data(balcal::app::simulate(c.model, c.plan, c.seed));
      for (const double set : c.plan.set_inclinations_deg) {
        const double raw_deg = balcal::rad_to_deg(1.5e-6 / std::sin(balcal::deg_to_rad(set)));
        for (const Method m : all_methods) {
          INFO(name_of(m) << " at " << set << ", decimals " << decimals);
          const auto s = evaluate_set(data, m, set);
          if (m == Method::TC) {
            // TC cannot absorb a bias: an error of order b/k rad in toolface (docs/methods.md).
            CHECK(s.toolface_error_deg.peak_to_peak > 0.1);
            continue;
          }
          const double gain = m == Method::EABC_mean ? 8 : 3;  // measured: up to 4.9 and 1.8
          CHECK(max_abs_error(s, true) < (decimals < 0 ? 1e-9 : gain * raw_deg));
          CHECK(max_abs_error(s, false) < (decimals < 0 ? 1e-9 : gain * raw_inclination_deg));
        }
      }
    }
  }
}

TEST_CASE("affine sensor (bias, scale, misalignment): balance methods still exact, unrounded") {
  SimulationConfig c = ideal_config(-1);
  c.model.bias_mg = {1.5, -2.0, 0.8};
  c.model.scale_error_ppm = {500, -300, 200};
  c.model.misalignment_mrad = {{{0, 0.5, -0.4}, {0.3, 0, 0.6}, {-0.2, 0.7, 0}}};
  const Averaged data(balcal::app::simulate(c.model, c.plan, c.seed));
  for (const double set : c.plan.set_inclinations_deg) {
    for (const Method m : {Method::BC, Method::ABC, Method::EABC_mean, Method::EABC, Method::LS}) {
      INFO(name_of(m) << " at " << set);
      const auto s = evaluate_set(data, m, set);
      CHECK(max_abs_error(s, true) < 1e-9);
      CHECK(max_abs_error(s, false) < 1e-9);
    }
  }
}

// --- The sensor and turntable terms -----------------------------------------------------------

TEST_CASE("sensor_output_v: each term as documented") {
  const Eigen::Vector3d g(0.6, 0, 0.8);
  SensorModel m = balcal::app::ideal_sensor_model();
  CHECK((balcal::app::sensor_output_v(m, g) - 5 * g).norm() < 1e-15);

  m.bias_mg = {2, 0, 0};
  CHECK(balcal::app::sensor_output_v(m, g)(0) == Approx(5 * (0.6 + 0.002)).epsilon(1e-14));
  m = balcal::app::ideal_sensor_model();
  m.scale_error_ppm = {0, 0, 1000};
  CHECK(balcal::app::sensor_output_v(m, g)(2) == Approx(5 * 0.8 * 1.001).epsilon(1e-14));
  m = balcal::app::ideal_sensor_model();
  m.quadratic_ug_per_g2 = {100, 0, 0};
  CHECK(balcal::app::sensor_output_v(m, g)(0) == Approx(5 * (0.6 + 100e-6 * 0.36)).epsilon(1e-14));
  m = balcal::app::ideal_sensor_model();
  m.cross_axis_ug_per_g2[0][2] = 50;  // x output gets 50 µg/g²·ax·az
  CHECK(balcal::app::sensor_output_v(m, g)(0) ==
        Approx(5 * (0.6 + 50e-6 * 0.6 * 0.8)).epsilon(1e-14));
  m = balcal::app::ideal_sensor_model();
  m.misalignment_mrad[1][0] = 1;  // y axis tilted 1 mrad towards x: y sees 1e-3·gx
  CHECK(balcal::app::sensor_output_v(m, g)(1) ==
        Approx(5 * 0.6e-3 / std::sqrt(1 + 1e-6)).epsilon(1e-12));

  m = balcal::app::ideal_sensor_model();
  m.noise_uv_rms = 100;
  m.output_decimals = -1;
  balcal::app::Rng rng(3);
  double sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    sum2 += (balcal::app::simulate_reading_v(m, g, rng) - 5 * g).squaredNorm();
  }
  CHECK(std::sqrt(sum2 / (3 * n)) == Approx(100e-6).epsilon(0.02));  // 100 µV rms per axis
}

TEST_CASE("true_attitude: ideal turntable, encoder quantisation, base tilt, wobble") {
  SensorModel m = balcal::app::ideal_sensor_model();
  const balcal::app::TurntableDeviation none;
  auto a = balcal::app::true_attitude(m, 3.0, 100.0, none);
  CHECK((a.gravity_g - balcal::gravity_vector_deg(3.0, 100.0)).norm() < 1e-15);
  CHECK(a.inclination_deg == Approx(3.0).epsilon(1e-13));
  CHECK(a.toolface_deg == Approx(100.0).epsilon(1e-13));

  m.encoder_resolution_deg = 0.018;  // T = 5° is reached at 278 counts = 5.004°
  a = balcal::app::true_attitude(m, 1.998, 5.0, none);
  CHECK(a.axis_toolface_deg == Approx(5.004).epsilon(1e-13));
  CHECK(a.axis_inclination_deg == Approx(1.998).epsilon(1e-13));  // 111 counts exactly
  CHECK(a.toolface_deg == Approx(5.004).epsilon(1e-12));

  m = balcal::app::ideal_sensor_model();
  m.base_tilt_cross_deg = 0.01;  // near vertical the toolface turns by atan(tan 0.01°/sin I)
  a = balcal::app::true_attitude(m, 0.612, 40.0, none);
  const double expected_turn = balcal::rad_to_deg(
      std::atan(std::tan(balcal::deg_to_rad(0.01)) / std::sin(balcal::deg_to_rad(0.612))));
  CHECK(balcal::wrap_deg_180(a.toolface_deg - 40.0) == Approx(expected_turn).epsilon(1e-3));
  CHECK(a.inclination_deg == Approx(std::hypot(0.612, 0.01)).epsilon(1e-4));
  m = balcal::app::ideal_sensor_model();
  m.base_tilt_inclination_deg = 0.01;  // adds to the inclination
  a = balcal::app::true_attitude(m, 0.612, 40.0, none);
  CHECK(a.inclination_deg == Approx(0.622).epsilon(1e-9));
  CHECK(a.toolface_deg == Approx(40.0).epsilon(1e-12));

  m = balcal::app::ideal_sensor_model();
  m.wobble_deg = 0.002;  // the axis tilts by 0.002°, whatever the toolface
  m.wobble_harmonic = 2;
  for (const double t : {0.0, 33.0, 100.0, 271.0}) {
    a = balcal::app::true_attitude(m, 0.0, t, none);
    CHECK(a.inclination_deg == Approx(0.002).epsilon(1e-9));
  }

  // Positioning errors add to the axis angles.
  m = balcal::app::ideal_sensor_model();
  balcal::app::TurntableDeviation d;
  d.inclination_error_deg = 0.001;
  d.toolface_error_deg = -0.003;
  a = balcal::app::true_attitude(m, 2.0, 50.0, d);
  CHECK(a.inclination_deg == Approx(2.001).epsilon(1e-12));
  CHECK(a.toolface_deg == Approx(49.997).epsilon(1e-12));
}

TEST_CASE("PreparedModel: the same doubles as the per-call functions") {
  // The default model, and one without rounding, with other tilts and a negative harmonic.
  SensorModel other = balcal::app::default_sensor_model();
  other.output_decimals = -1;
  other.base_tilt_inclination_deg = -0.3;
  other.base_tilt_cross_deg = 0.07;
  other.wobble_harmonic = -1;
  other.wobble_phase_deg = -400;
  other.misalignment_mrad[2][0] = 3;
  const auto bits = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
  };
  for (const SensorModel& m : {balcal::app::default_sensor_model(), other}) {
    const balcal::app::PreparedModel prepared(m);
    balcal::app::Rng draws(11);
    for (const double inclination : {0.0, 0.612, 5.004, 90.0}) {
      for (const double toolface : {0.0, 5.0, 185.0, 355.0, 360.0}) {
        const balcal::app::TurntableDeviation d = balcal::app::draw_turntable_deviation(m, draws);
        const Eigen::Vector3d g = balcal::app::true_attitude(m, inclination, toolface, d).gravity_g;
        REQUIRE(bits(balcal::app::true_gravity_g(prepared, inclination, toolface, d), g));
        const Eigen::Vector3d out = balcal::app::sensor_output_v(m, g);
        REQUIRE(bits(balcal::app::sensor_output_v(prepared, g), out));
        balcal::app::Rng a(7);
        balcal::app::Rng b(7);
        REQUIRE(bits(balcal::app::reading_from_output_v(prepared, out, a),
                     balcal::app::simulate_reading_v(m, g, b)));

        // A position: its deviation, then the readings, averaged (10 readings: a block and a
        // part, see simulate_position_mean_v()).
        const auto seed = static_cast<std::uint64_t>(1000 * inclination + toolface);
        balcal::app::Rng p(seed);
        balcal::app::Rng q(seed);
        const Eigen::Vector3d mean =
            balcal::app::simulate_position_mean_v(prepared, inclination, toolface, 10, p);
        const Eigen::Vector3d g_q =
            balcal::app::true_attitude(m, inclination, toolface, q).gravity_g;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int r = 0; r < 10; ++r) sum += balcal::app::simulate_reading_v(m, g_q, q);
        REQUIRE(bits(mean, sum / 10.0));
        REQUIRE(p.next_u64() == q.next_u64());
      }
    }
  }
}

TEST_CASE("a term switched off does not change the other terms' random numbers") {
  SimulationConfig with_noise;
  SimulationConfig without_play = with_noise;
  without_play.model.axis_play_deg = 0;
  without_play.model.toolface_positioning_noise_deg = 0;
  const auto a = balcal::app::simulate(with_noise.model, with_noise.plan, with_noise.seed);
  const auto b = balcal::app::simulate(without_play.model, without_play.plan, without_play.seed);
  REQUIRE(a.size() == b.size());
  // Consecutive readings at one position differ by the sensor noise alone, which is the same
  // draw in both runs.
  for (std::size_t i = 1; i < a.size(); ++i) {
    if (i % 4 == 0) continue;
    CHECK((a[i].reading_v - a[i - 1].reading_v - (b[i].reading_v - b[i - 1].reading_v)).norm() <
          2.1e-5);
  }
}

// --- The default model gives figures of the paper's order -------------------------------------

TEST_CASE("default model: the paper's evaluation gives figures of the paper's order") {
  const SimulationConfig c;
  const Averaged data(balcal::app::simulate(c.model, c.plan, c.seed));
  // docs/simulator.md tabulates these; here the claims it makes about them.
  const std::map<double, std::pair<double, double>> tc_pp_range{{5.004, {0.3, 1.0}},
                                                                {3.006, {0.4, 1.2}},
                                                                {1.998, {0.5, 1.6}},
                                                                {1.206, {1.0, 2.5}},
                                                                {0.612, {2.0, 4.5}}};
  for (const double set : c.plan.set_inclinations_deg) {
    INFO("set " << set);
    const auto tc = evaluate_set(data, Method::TC, set);
    const auto abc = evaluate_set(data, Method::ABC, set);
    const auto eabc = evaluate_set(data, Method::EABC_mean, set);
    const auto sector = evaluate_set(data, Method::EABC, set);
    CHECK(tc.toolface_error_deg.peak_to_peak > tc_pp_range.at(set).first);
    CHECK(tc.toolface_error_deg.peak_to_peak < tc_pp_range.at(set).second);
    CHECK(std::abs(tc.toolface_error_deg.mean) >
          0.05);  // the base tilt: a toolface offset ∝ 1/sin I
    CHECK(abc.toolface_error_deg.std_dev < tc.toolface_error_deg.std_dev / 3);
    CHECK(sector.toolface_error_deg.std_dev < abc.toolface_error_deg.std_dev);
    CHECK(eabc.toolface_error_deg.std_dev < tc.toolface_error_deg.std_dev);
    CHECK(std::abs(abc.toolface_error_deg.mean) < 0.05);  // balance absorbs the base tilt
    CHECK(std::abs(abc.inclination_error_deg.mean) < 0.003);
    CHECK(abc.inclination_error_deg.std_dev < 0.006);
    CHECK(tc.inclination_error_deg.std_dev > 0.005);
  }
}

// --- Model files ------------------------------------------------------------------------------

namespace {

SimulationConfig unusual_config() {
  SimulationConfig c;
  c.seed = 18446744073709551615ULL;
  c.model.sensitivity_v_per_g = 2.5;
  c.model.bias_mg = {0.1 + 0.2, -1e-7, 3};
  c.model.misalignment_mrad[2][1] = 1.0 / 3;
  c.model.cross_axis_ug_per_g2[1][0] = -12.5;
  c.model.noise_uv_rms = 77.7;
  c.model.output_decimals = 6;
  c.model.wobble_harmonic = -3;
  c.plan.set_inclinations_deg = {2.5, 0.1};
  c.plan.toolface_step_deg = 30;
  c.plan.tc_positions = false;
  c.plan.readings_per_position = 2;
  return c;
}

}  // namespace

TEST_CASE("model: the comment header round-trips through the parser") {
  const SimulationConfig c = unusual_config();
  const std::string text = csv_text(c);
  std::istringstream in(text);
  CHECK(balcal::app::read_model_from_csv_header(in, "x.csv") == c);

  // Every parameter is in the header, once; the temperature keys only with temperatures (a
  // file without them keeps its bytes).
  const std::vector<std::string> lines = lines_of(text);
  SimulationConfig hot = c;
  hot.plan.temperatures_c = {25, 150.5};
  hot.model.bias_tc_ug[2][1] = 1.0 / 3;
  const std::string hot_text = csv_text(hot);
  const std::vector<std::string> hot_lines = lines_of(hot_text);
  for (const auto& p : balcal::app::model_parameters()) {
    const std::string line = "# " + p.key + " = " + balcal::app::parameter_value(c, p.key);
    CHECK(std::count(lines.begin(), lines.end(), line) == (p.group == "Temperature" ? 0 : 1));
    const std::string hot_line = "# " + p.key + " = " + balcal::app::parameter_value(hot, p.key);
    CHECK(std::count(hot_lines.begin(), hot_lines.end(), hot_line) == 1);
  }
  std::istringstream hot_in(hot_text);
  CHECK(balcal::app::read_model_from_csv_header(hot_in, "x.csv") == hot);

  // And the model file form.
  std::istringstream model(balcal::app::format_model(c));
  CHECK(balcal::app::read_model_text(model, "m.txt") == c);

  const auto rows = data_rows(text);
  CHECK(rows.size() == 2 * 13 * 2);
  CHECK(rows[0][2].size() - rows[0][2].find('.') - 1 == 6);  // output_decimals = 6
}

TEST_CASE("model: keys not given keep the base values; comments, blanks and CRLF accepted") {
  std::istringstream in("# a comment\r\n\r\n  bias_x_mg = 0.5\r\nsets_deg = 1, 2,3\nseed=9\n");
  const SimulationConfig c = balcal::app::read_model_text(in, "m.txt");
  SimulationConfig expected;
  expected.model.bias_mg[0] = 0.5;
  expected.plan.set_inclinations_deg = {1, 2, 3};
  expected.seed = 9;
  CHECK(c == expected);
}

TEST_CASE("model: bad files throw InputError naming file, line and key") {
  struct Case {
    std::string text;
    long line;
    std::string key;
    std::string message_part;
  };
  const std::vector<Case> cases{
      {"seed = 1\n\nbias_q_mg = 1\n", 3, "bias_q_mg", "unknown key"},
      {"# c\nnoise_uv_rms = loud\n", 2, "noise_uv_rms", "not a finite number"},
      {"noise_uv_rms = -1\n", 1, "noise_uv_rms", "out of range"},
      {"bias_x_mg = 1e999\n", 1, "bias_x_mg", "not a finite number"},
      {"bias_x_mg = nan\n", 1, "bias_x_mg", "not a finite number"},
      {"output_decimals = 2.5\n", 1, "output_decimals", "not an integer"},
      {"tc_positions = maybe\n", 1, "tc_positions", "not true or false"},
      {"seed = -4\n", 1, "seed", "not an integer"},
      {"sets_deg = 1,,2\n", 1, "sets_deg", "missing value"},
      {"sets_deg = 1, 200\n", 1, "sets_deg", "out of range"},
      {"bias_x_mg = 1\nbias_x_mg = 2\n", 2, "bias_x_mg", "given twice"},
      {"bias_x_mg 1\n", 1, "", "expected 'key = value'"},
      {"bias_x_mg =\n", 1, "bias_x_mg", "missing value"},
  };
  for (const Case& k : cases) {
    INFO(k.text);
    std::istringstream in(k.text);
    try {
      (void)balcal::app::read_model_text(in, "bad_model.txt");
      FAIL("no InputError");
    } catch (const InputError& e) {
      CHECK(e.file() == "bad_model.txt");
      CHECK(e.line() == k.line);
      CHECK(e.column() == k.key);
      CHECK_THAT(e.what(), Catch::Contains(k.message_part));
      CHECK_THAT(e.what(), Catch::StartsWith("bad_model.txt:" + std::to_string(k.line) + ":"));
    }
  }
}

TEST_CASE("model: inconsistent plans are rejected by validate") {
  SimulationConfig c;
  c.plan.toolface_stop_deg = -5;
  CHECK_THROWS_AS(balcal::app::validate(c, "x"), InputError);
  try {
    balcal::app::validate(c, "x");
  } catch (const InputError& e) {
    CHECK(e.column() == "toolface_stop_deg");
  }
  c = SimulationConfig{};
  c.plan.set_inclinations_deg.clear();
  c.plan.tc_positions = false;
  CHECK_THROWS_AS(balcal::app::validate(c, "x"), InputError);
  c = SimulationConfig{};
  c.plan.toolface_step_deg = 1e-5;  // 36 million positions per set
  CHECK_THROWS_AS(balcal::app::validate(c, "x"), InputError);
  c = SimulationConfig{};
  c.model.noise_uv_rms = -3;  // set in the struct, not parsed
  CHECK_THROWS_AS(balcal::app::validate(c, "x"), InputError);
  std::ostringstream out;
  CHECK_THROWS_AS(balcal::app::write_simulation_csv(out, c.model, c.plan, c.seed), InputError);
  CHECK(out.str().empty());

  std::istringstream missing("# seed = 1\ninclination_deg,toolface_deg,ax,ay,az\n");
  CHECK_THROWS_AS(balcal::app::read_model_from_csv_header(missing, "y.csv"), InputError);
}

// --- The command ------------------------------------------------------------------------------

namespace {

struct CliResult {
  std::string out;
  std::optional<std::string> error;  ///< what() of an InputError or CLI11 error
};

CliResult run_cli(std::vector<std::string> args) {
  CLI::App app("balcal");
  app.require_subcommand(1);
  balcal::cli::add_simulate_command(app);
  std::vector<const char*> argv{"balcal"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream captured;
  std::streambuf* old = std::cout.rdbuf(captured.rdbuf());
  CliResult r;
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const InputError& e) {
    r.error = e.what();
  } catch (const CLI::Error& e) {
    r.error = e.what();
  } catch (const std::runtime_error& e) {  // a failed write (OutputError)
    r.error = e.what();
  }
  std::cout.rdbuf(old);
  r.out = captured.str();
  return r;
}

}  // namespace

TEST_CASE("balcal simulate: stdout, -o, --seed, options over --model, --from, --print-model") {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("balcal_test_simulate_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);

  const CliResult def = run_cli({"simulate"});
  REQUIRE(!def.error);
  CHECK(def.out == csv_text(SimulationConfig{}));

  const std::string out = (dir / "a.csv").string();
  REQUIRE(!run_cli({"simulate", "--seed", "5", "-o", out}).error);
  SimulationConfig seeded;
  seeded.seed = 5;
  CHECK(read_file(out) == csv_text(seeded));

  // Model file, then an option overriding one of its values.
  const std::string model = (dir / "m.txt").string();
  {
    std::ofstream m(model);
    m << "# test model\nnoise_uv_rms = 0\nbias_x_mg = 4\nsets_deg = 1.206\n";
  }
  const CliResult r =
      run_cli({"simulate", "--model", model, "--bias-x-mg", "-0.5", "--sets-deg", "2,1"});
  REQUIRE(!r.error);
  SimulationConfig expected;
  expected.model.noise_uv_rms = 0;
  expected.model.bias_mg[0] = -0.5;
  expected.plan.set_inclinations_deg = {2, 1};
  CHECK(r.out == csv_text(expected));

  // --from regenerates a file byte for byte.
  const CliResult again = run_cli({"simulate", "--from", out});
  REQUIRE(!again.error);
  CHECK(again.out == read_file(out));

  // --print-model writes a model file that reads back to the same configuration.
  const CliResult printed = run_cli({"simulate", "--print-model", "--seed", "11"});
  REQUIRE(!printed.error);
  std::istringstream pin(printed.out);
  SimulationConfig eleven;
  eleven.seed = 11;
  CHECK(balcal::app::read_model_text(pin, "printed") == eleven);

  // The bundled sample model file is the default model.
  std::ifstream sample_model(std::string(BALCAL_SOURCE_DIR) + "/data/sample_model.txt");
  REQUIRE(sample_model.good());
  CHECK(balcal::app::read_model_text(sample_model, "data/sample_model.txt", eleven) ==
        SimulationConfig{});
  std::filesystem::remove_all(dir);
}

TEST_CASE("balcal simulate: bad options give a clear error and no output file") {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("balcal_test_simulate_bad_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "never.csv").string();

  CliResult r = run_cli({"simulate", "-o", out, "--noise-uv-rms", "loud"});
  REQUIRE(r.error);
  CHECK_THAT(*r.error, Catch::Contains("--noise-uv-rms") && Catch::Contains("not a finite number"));
  r = run_cli({"simulate", "-o", out, "--toolface-stop-deg", "-10"});
  REQUIRE(r.error);
  CHECK_THAT(*r.error, Catch::Contains("toolface_stop_deg"));
  r = run_cli({"simulate", "-o", out, "--seed"});
  CHECK(r.error);
  r = run_cli({"simulate", "-o", out, "--no-such-option", "1"});
  CHECK(r.error);
  const std::string bad_model = (dir / "bad.txt").string();
  {
    std::ofstream m(bad_model);
    m << "noise_uv_rms = 1\nwobble = 3\n";
  }
  r = run_cli({"simulate", "-o", out, "--model", bad_model});
  REQUIRE(r.error);
  CHECK_THAT(*r.error, Catch::StartsWith(bad_model + ":2: column 'wobble'"));
  r = run_cli({"simulate", "-o", out, "--model", (dir / "missing.txt").string()});
  CHECK(r.error);
  r = run_cli({"simulate", "-o", (dir / "no_dir" / "x.csv").string()});
  CHECK(r.error);
  CHECK(!std::filesystem::exists(out));
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    CHECK(entry.path().filename() == "bad.txt");  // no temporary left behind
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("balcal simulate --help names every option with its unit") {
  CLI::App app("balcal");
  balcal::cli::add_simulate_command(app);
  CLI::App* cmd = app.get_subcommand("simulate");
  const std::string help = cmd->help();
  for (const auto& p : balcal::app::model_parameters()) {
    std::string name = "--" + p.key;
    std::replace(name.begin(), name.end(), '_', '-');
    CHECK_THAT(help, Catch::Contains(name));
    if (!p.unit.empty()) CHECK_THAT(help, Catch::Contains("(" + p.unit + ")"));
  }
  CHECK_THAT(help, Catch::Contains("Example"));
}

// --- Temperature ------------------------------------------------------------------------------

TEST_CASE(
    "temperature: the model's terms at a temperature are the polynomials of docs/simulator.md") {
  const SensorModel m = balcal::app::default_sensor_model();
  CHECK(balcal::app::model_at_temperature(m, 25) == m);  // the reference: the model itself
  const SensorModel hot = balcal::app::model_at_temperature(m, 125);
  const double d = 100;
  for (int i = 0; i < 3; ++i) {
    INFO("axis " << i);
    CHECK(hot.scale_error_ppm[i] ==
          Approx(m.scale_error_ppm[i] + m.scale_tc_ppm[0][i] * d + m.scale_tc_ppm[1][i] * d * d +
                 m.scale_tc_ppm[2][i] * d * d * d)
              .epsilon(1e-14));
    CHECK(hot.bias_mg[i] ==
          Approx(m.bias_mg[i] + 1e-3 * (m.bias_tc_ug[0][i] * d + m.bias_tc_ug[1][i] * d * d +
                                        m.bias_tc_ug[2][i] * d * d * d))
              .epsilon(1e-14));
    for (int j = 0; j < 3; ++j) {
      CHECK(hot.misalignment_mrad[i][j] ==
            Approx(m.misalignment_mrad[i][j] + 1e-3 * m.misalignment_tc_urad_per_c[i][j] * d)
                .margin(1e-15));
    }
  }
  // The x bias at 125 °C by hand: 1.2 mg + (20·100 + 0.06·100² − 2e-4·100³) µg = 3.6 mg.
  CHECK(hot.bias_mg[0] == Approx(3.6).epsilon(1e-14));
  // The turntable and the rest of the sensor do not change.
  CHECK(hot.noise_uv_rms == m.noise_uv_rms);
  CHECK(hot.wobble_deg == m.wobble_deg);
  CHECK(hot.quadratic_ug_per_g2 == m.quadratic_ug_per_g2);
}

TEST_CASE("temperature: sessions at a list of temperatures, one generator for the file") {
  SimulationConfig c;
  c.plan.set_inclinations_deg = {1.2, 0.612};
  const auto plain = balcal::app::simulate(c.model, c.plan, c.seed);
  SimulationConfig t = c;
  t.plan.temperatures_c = {25, 75, 125, 150};
  const auto rows = balcal::app::simulate(t.model, t.plan, t.seed);
  REQUIRE(rows.size() == 4 * plain.size());
  // At the reference temperature the first session is the plain file, reading for reading.
  for (std::size_t i = 0; i < plain.size(); ++i) {
    REQUIRE(rows[i].reading_v == plain[i].reading_v);
    CHECK(rows[i].sensor_temperature_c == 25);
    CHECK(rows[i].recorded_temperature_c == 25);
    CHECK(std::isnan(plain[i].sensor_temperature_c));
  }
  // Later sessions: their temperature, the same positions, the readings moved by the model at
  // that temperature (the noise-free output of z-up differs from 25 °C's by the z bias and
  // scale changes, within the noise of 4 readings).
  const balcal::app::PreparedModel at_150(balcal::app::model_at_temperature(t.model, 150));
  const balcal::app::PreparedModel at_25(t.model);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d shift =
      balcal::app::sensor_output_v(at_150, up) - balcal::app::sensor_output_v(at_25, up);
  const std::size_t n = plain.size();
  Eigen::Vector3d z_up_150 = Eigen::Vector3d::Zero();
  Eigen::Vector3d z_up_25 = Eigen::Vector3d::Zero();
  for (std::size_t r = 8; r < 12; ++r) {  // TC's z-up: the third position, rows 8..11
    CHECK(rows[3 * n + r].nominal.inclination_deg == 0);
    CHECK(rows[3 * n + r].sensor_temperature_c == 150);
    z_up_150 += rows[3 * n + r].reading_v / 4;
    z_up_25 += rows[r].reading_v / 4;
  }
  INFO("shift " << shift.transpose() << ", measured " << (z_up_150 - z_up_25).transpose());
  CHECK(std::abs(shift.z()) > 0.05);                    // tens of mg at 5 V/g
  CHECK(((z_up_150 - z_up_25) - shift).norm() < 1e-3);  // 130 µV noise, 4 readings, two sessions

  // The CSV: a temperature_c column of the recorded temperature, 2 decimals.
  const std::vector<std::string> lines = lines_of(csv_text(t));
  const auto header = std::find_if(lines.begin(), lines.end(),
                                   [](const std::string& l) { return !l.starts_with("#"); });
  REQUIRE(header != lines.end());
  CHECK(*header == "inclination_deg,toolface_deg,ax,ay,az,temperature_c");
  CHECK(header[1].ends_with(",25.00"));
  CHECK(lines.back().ends_with(",150.00"));
}

TEST_CASE("temperature: a cooling sweep with a lagging recorded temperature") {
  SimulationConfig c;
  c.plan.set_inclinations_deg = {1.2};
  c.plan.temperatures_c = {150};
  c.plan.temperature_rate_c_per_position = -0.25;
  c.model.temperature_lag_positions = 10;
  const auto rows = balcal::app::simulate(c.model, c.plan, c.seed);
  const int per = c.plan.readings_per_position;
  REQUIRE(rows.size() == static_cast<std::size_t>(76 * per));
  CHECK(rows[0].sensor_temperature_c == 150);
  CHECK(rows[0].recorded_temperature_c == 150);
  CHECK(rows[static_cast<std::size_t>(per)].sensor_temperature_c == 149.75);
  CHECK(rows.back().sensor_temperature_c == 150 - 0.25 * 75);
  // A first-order lag of a ramp a per position settles a/(e^(1/τ) − 1) behind it (≈ a·(τ − ½)),
  // here 2.44 °C; after 75 positions (7.5 τ) within 0.1 % of that.
  const double behind = rows.back().recorded_temperature_c - rows.back().sensor_temperature_c;
  const double settled = 0.25 / (std::exp(0.1) - 1);
  CHECK(behind == Approx(settled).epsilon(1e-3));
  // Without the lag, recorded = sensor.
  c.model.temperature_lag_positions = 0;
  const auto no_lag = balcal::app::simulate(c.model, c.plan, c.seed);
  CHECK(no_lag.back().recorded_temperature_c == no_lag.back().sensor_temperature_c);
  // A sweep that would leave −60…300 °C is refused, naming the key.
  c.plan.temperature_rate_c_per_position = -5;
  CHECK_THROWS_WITH(balcal::app::validate(c, "m.txt"),
                    Catch::Contains("temperature_rate_c_per_position"));
}

TEST_CASE("temperature: balcal simulate --temperatures, --from and bad values") {
  const CliResult r = run_cli({"simulate", "--temperatures", "25,150", "--sets-deg", "1"});
  REQUIRE(!r.error);
  SimulationConfig c;
  c.plan.set_inclinations_deg = {1};
  c.plan.temperatures_c = {25, 150};
  CHECK(r.out == csv_text(c));
  std::istringstream in(r.out);
  CHECK(balcal::app::read_model_from_csv_header(in, "t.csv") == c);
  const CliResult bad = run_cli({"simulate", "--temperatures", "25,400"});
  REQUIRE(bad.error);
  CHECK_THAT(*bad.error, Catch::Contains("--temperatures-c") && Catch::Contains("out of range"));
  // A model file may say "no temperatures" (what --print-model writes by default).
  std::istringstream model("temperatures_c =\n");
  CHECK(balcal::app::read_model_text(model, "m.txt").plan.temperatures_c.empty());
}
