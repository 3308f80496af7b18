// End-to-end tests of the balcal executable: golden output on the bundled sample, an independent
// recomputation of one set's figures, bad input, and simulate → stats.

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "cli_support.hpp"
#include "isa/batch_solver.hpp"

using balcal::test::run_balcal;
using balcal::test::sample_path;

namespace {

// ---- An independent implementation of the paper's protocol, plain arithmetic only. ----------

using Vec = std::array<double, 3>;
using Mat = std::array<Vec, 3>;  // row-major

constexpr double pi = 3.14159265358979323846;

Vec gravity(double inc_deg, double tf_deg) {
  const double i = inc_deg * pi / 180, t = tf_deg * pi / 180;
  return {std::sin(i) * std::cos(t), std::sin(i) * std::sin(t), std::cos(i)};
}

/// Inverse by cofactors.
Mat inverse(const Mat& a) {
  Mat c;
  c[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
  c[0][1] = a[0][2] * a[2][1] - a[0][1] * a[2][2];
  c[0][2] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
  c[1][0] = a[1][2] * a[2][0] - a[1][0] * a[2][2];
  c[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
  c[1][2] = a[0][2] * a[1][0] - a[0][0] * a[1][2];
  c[2][0] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
  c[2][1] = a[0][1] * a[2][0] - a[0][0] * a[2][1];
  c[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
  const double det = a[0][0] * c[0][0] + a[0][1] * c[1][0] + a[0][2] * c[2][0];
  for (auto& row : c)
    for (double& x : row) x /= det;
  return c;
}

Mat multiply(const Mat& a, const Mat& b) {
  Mat c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[i][j] += a[i][k] * b[k][j];
  return c;
}

Vec correct(const Mat& c, const Vec& m) {
  return {c[0][0] * m[0] + c[0][1] * m[1] + c[0][2] * m[2],
          c[1][0] * m[0] + c[1][1] * m[1] + c[1][2] * m[2],
          c[2][0] * m[0] + c[2][1] * m[1] + c[2][2] * m[2]};
}

/// C = W·S⁻¹ for three positions (columns).
Mat triplet_matrix(const std::array<Vec, 3>& w_cols, const std::array<Vec, 3>& s_cols) {
  Mat w, s;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      w[i][k] = w_cols[k][i];
      s[i][k] = s_cols[k][i];
    }
  return multiply(w, inverse(s));
}

struct Pos {
  double inc, tf;
  Vec sum{};
  int n = 0;
  Vec mean() const { return {sum[0] / n, sum[1] / n, sum[2] / n}; }
};

/// Reads the CSV: header names, '#' comments, rows averaged per exact (I, T).
std::vector<Pos> read_positions(const std::string& path) {
  std::istringstream in(balcal::test::read_file(path));
  std::string line;
  std::vector<std::string> header;
  std::map<std::pair<double, double>, std::size_t> index;
  std::vector<Pos> out;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ls(line);
    std::string f;
    while (std::getline(ls, f, ',')) fields.push_back(f);
    if (header.empty()) {
      header = fields;
      continue;
    }
    auto get = [&](const char* name) {
      const auto it = std::find(header.begin(), header.end(), name);
      return std::stod(fields[static_cast<std::size_t>(it - header.begin())]);
    };
    const double inc = get("inclination_deg"), tf = get("toolface_deg");
    const auto [it, inserted] = index.try_emplace({inc, tf}, out.size());
    if (inserted) out.push_back({inc, tf});
    Pos& p = out[it->second];
    p.sum[0] += get("ax");
    p.sum[1] += get("ay");
    p.sum[2] += get("az");
    ++p.n;
  }
  return out;
}

struct Figures {
  double dI_aver, dI_pp, dT_aver, dT_pp, sigma_I, sigma_T;
};

Figures figures_of(const std::vector<double>& dI, const std::vector<double>& dT) {
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  auto sd = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1));
  };
  auto pp = [](const std::vector<double>& v) {
    return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
  };
  return {mean(dI), pp(dI), mean(dT), pp(dT), sd(dI), sd(dT)};
}

/// Errors of every position of the set at `inc` corrected by `c`.
Figures evaluate_set(const std::vector<Pos>& positions, double inc, const Mat& c) {
  std::vector<double> dI, dT;
  for (const Pos& p : positions) {
    if (p.inc != inc) continue;
    const Vec g = correct(c, p.mean());
    const double I = std::atan2(std::hypot(g[0], g[1]), g[2]) * 180 / pi;
    const double T = std::atan2(g[1], g[0]) * 180 / pi;
    double d = std::fmod(T - p.tf, 360.0);
    if (d > 180) d -= 360;
    if (d <= -180) d += 360;
    dI.push_back(I - p.inc);
    dT.push_back(d);
  }
  REQUIRE(dI.size() >= 3);
  return figures_of(dI, dT);
}

const Pos& find(const std::vector<Pos>& positions, double inc, double tf) {
  const auto it = std::find_if(positions.begin(), positions.end(), [&](const Pos& p) {
    return std::abs(p.inc - inc) < 1e-9 && std::abs(p.tf - tf) < 1e-9;
  });
  REQUIRE(it != positions.end());
  return *it;
}

/// The row of `method` at the set nearest `inc` in `balcal stats --format csv` output.
std::vector<double> csv_row(const std::string& csv, const std::string& method, double inc) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string x;
    while (std::getline(ls, x, ',')) f.push_back(x);
    if (f.size() == 9 && f[0] == method && std::abs(std::stod(f[1]) - inc) < 1e-6) {
      std::vector<double> v;
      for (std::size_t i = 3; i < 9; ++i) v.push_back(std::stod(f[i]));
      return v;
    }
  }
  FAIL("no csv row for " << method << " at " << inc);
  return {};
}

}  // namespace

TEST_CASE("stats on the bundled sample matches the golden CSV") {
  const auto r = run_balcal("stats --format csv");
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  const std::string golden =
      balcal::test::read_file(std::string(BALCAL_SOURCE_DIR) + "/tests/golden/sample_stats.csv");
  REQUIRE(!golden.empty());
  CHECK(r.out == golden);
}

TEST_CASE("one set's TC and ABC figures recomputed from the raw CSV with plain arithmetic") {
  const std::vector<Pos> positions = read_positions(sample_path());
  const double inc = 1.998;

  // TC: W = identity, S = [x-up y-up z-up].
  const Mat tc = triplet_matrix({Vec{1, 0, 0}, Vec{0, 1, 0}, Vec{0, 0, 1}},
                                {find(positions, 90, 0).mean(), find(positions, 90, 90).mean(),
                                 find(positions, 0, 0).mean()});
  // ABC: the mean of the four cyclic triplets of T = 45°, 135°, 225°, 315° at the set's own I.
  const std::array<double, 4> t{45, 135, 225, 315};
  Mat abc{};
  for (int k = 0; k < 4; ++k) {
    std::array<Vec, 3> w, s;
    for (int j = 0; j < 3; ++j) {
      const double tf = t[static_cast<std::size_t>((k + j) % 4)];
      w[static_cast<std::size_t>(j)] = gravity(inc, tf);
      s[static_cast<std::size_t>(j)] = find(positions, inc, tf).mean();
    }
    const Mat c = triplet_matrix(w, s);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) abc[i][j] += c[i][j] / 4;
  }

  const auto r = run_balcal("stats --format csv --methods TC,ABC");
  REQUIRE(r.exit_code == 0);
  for (const auto& [name, c] : {std::pair<std::string, Mat>{"TC", tc}, {"ABC", abc}}) {
    INFO(name);
    const Figures f = evaluate_set(positions, inc, c);
    const std::vector<double> app = csv_row(r.out, name, inc);
    CHECK(app[0] == Approx(f.dI_aver).margin(1e-10));
    CHECK(app[1] == Approx(f.dI_pp).margin(1e-10));
    CHECK(app[2] == Approx(f.dT_aver).margin(1e-10));
    CHECK(app[3] == Approx(f.dT_pp).margin(1e-10));
    CHECK(app[4] == Approx(f.sigma_I).margin(1e-10));
    CHECK(app[5] == Approx(f.sigma_T).margin(1e-10));
  }
}

namespace {

/// The simulator's default model with every error term set to zero except those named in
/// `keep` (key prefixes), unrounded output. Written as a model file for --model.
std::string model_with_only(const std::vector<std::string>& keep) {
  const auto printed = run_balcal("simulate --print-model");
  REQUIRE(printed.exit_code == 0);
  const std::vector<std::string> error_terms{
      "scale_error_",         "bias_",     "misalignment_", "quadratic_",
      "cross_axis_",          "noise_",    "encoder_",      "inclination_positioning",
      "toolface_positioning", "axis_play", "base_tilt_",    "wobble_deg",
      "wobble_phase"};
  std::istringstream in(printed.out);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    const auto starts = [&](const std::string& p) { return line.rfind(p, 0) == 0; };
    const bool is_error_term = std::any_of(error_terms.begin(), error_terms.end(), starts) &&
                               std::none_of(keep.begin(), keep.end(), starts);
    if (is_error_term) {
      out << line.substr(0, line.find('=')) << "= 0\n";
    } else if (starts("output_decimals")) {
      out << "output_decimals = -1\n";
    } else {
      out << line << '\n';
    }
  }
  return out.str();
}

/// `balcal stats --format csv` of data simulated with `model`, all methods.
std::string stats_of_model(const std::string& name, const std::string& model) {
  const auto dir = balcal::test::temp_dir(name);
  balcal::test::write_file(dir / "model.txt", model);
  const auto sim = run_balcal("simulate --model '" + (dir / "model.txt").string() + "' -o '" +
                              (dir / "data.csv").string() + "'");
  REQUIRE(sim.exit_code == 0);
  const auto r = run_balcal("stats --format csv --methods TC,BC,ABC,EABC-mean,EABC,LS '" +
                            (dir / "data.csv").string() + "'");
  REQUIRE(r.exit_code == 0);
  return r.out;
}

}  // namespace

TEST_CASE("simulate -> stats: every error term off gives zero error for every method") {
  const std::string csv = stats_of_model("ideal", model_with_only({}));
  for (const char* method : {"TC", "BC", "ABC", "EABC-mean", "EABC", "LS"}) {
    for (const double inc : {5.004, 3.006, 1.998, 1.206, 0.612}) {
      INFO(method << " at " << inc);
      for (const double figure : csv_row(csv, method, inc)) CHECK(std::abs(figure) < 1e-9);
    }
  }
}

TEST_CASE("simulate -> stats: with bias and scale only, balance methods are exact and TC is not") {
  const std::string csv = stats_of_model("bias_scale", model_with_only({"bias_", "scale_error_"}));
  for (const double inc : {5.004, 3.006, 1.998, 1.206, 0.612}) {
    for (const char* method : {"BC", "ABC", "EABC-mean", "EABC", "LS"}) {
      INFO(method << " at " << inc);
      for (const double figure : csv_row(csv, method, inc)) CHECK(std::abs(figure) < 1e-9);
    }
    // TC leaves G = g − C·b·(gx + gy + gz − 1): a horizontal error ∝ sin I, so a toolface error
    // of order |b|/k radians at every inclination (bias 1.2–2.4 mg here: dT p-p ≈ 0.22°).
    const std::vector<double> tc = csv_row(csv, "TC", inc);
    INFO("TC at " << inc);
    CHECK(tc[3] > 0.1);  // dT p-p, degrees
    CHECK(tc[3] < 0.5);
  }
}

TEST_CASE("design --isa: the named batch solver runs the Monte Carlo; an unknown one is refused") {
  const std::string run = "design --inclinations 1 --methods ABC,EABC --trials 8 --timing";
  const auto scalar = run_balcal(run + " --isa scalar");
  INFO(scalar.err);
  REQUIRE(scalar.exit_code == 0);
  CHECK(scalar.err.find("threads (scalar batch solver)") != std::string::npos);
  const auto widest = run_balcal(run);
  REQUIRE(widest.exit_code == 0);
  CHECK(widest.err.find(std::string("threads (") +
                        std::string(balcal::app::widest_batch_solver().name) + " batch solver)") !=
        std::string::npos);
  // The same table: the sets differ in the last bits only, far below the text format's digits
  // (the csv and json formats print every digit).
  CHECK(widest.out == scalar.out);
  const auto bogus = run_balcal(run + " --isa neon");
  CHECK(bogus.exit_code == 2);
  CHECK(bogus.out.empty());
  CHECK(bogus.err.find("--isa: ") != std::string::npos);
}
