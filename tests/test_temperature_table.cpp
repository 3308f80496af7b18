// The table over temperature × inclination (TemperatureTable, solve(table, M, t)): exactness at
// every calibration (temperature, inclination) on a sensor whose K and b are affine at each
// temperature, the interpolation error between calibration temperatures against its closed form
// and against the h²/8·∂²C/∂t² derivation (docs/correction-table.md), clamping and its statuses.

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>

#include "balcal/balcal.hpp"
#include "balcal/temperature_table.hpp"
#include "core_test_support.hpp"
#include "table_test_support.hpp"

namespace {

using balcal::CombineRule;
using balcal::TableRange;
using balcal::TemperatureRange;
using balcal::TemperatureTableStatus;
using balcal::Vector3;
using balcal_test::AffineSensor;
using balcal_test::ThermalSensor;

using balcal_test::calibrated;

// A downhole range calibrated at four temperatures (spacings 50, 50, 25 °C) and three
// inclinations.
constexpr std::array<double, 4> kTemperatures{25.0, 75.0, 125.0, 150.0};
constexpr std::array<double, 3> kInclinations{0.612, 3.006, 30.0};

template <class S>
using Table = balcal::TemperatureTable<S, 6, 4>;

template <class S>
Table<S> table_of(int which, const ThermalSensor& sensor) {
  Table<S> t;
  for (const int k : {2, 0, 3, 1}) {  // any order
    const AffineSensor at_t = sensor.at(kTemperatures[k]);
    for (const int i : {1, 2, 0}) {
      const S ic = static_cast<S>(kInclinations[i]);
      REQUIRE(t.add(static_cast<S>(kTemperatures[k]), ic,
                    calibrated<S>(balcal_test::table_design<S>(which, ic), at_t)) ==
              TemperatureTableStatus::ok);
    }
  }
  return t;
}

/// The exact correction of an affine sensor at inclination I (docs/correction-table.md):
/// C* = (K + b·e_zᵀ·sec I)⁻¹, every group matrix of every rule.
Eigen::Matrix3d exact_correction(const AffineSensor& s, double i_deg) {
  Eigen::Matrix3d a = s.model.K;
  a.col(2) += s.model.b / std::cos(balcal::deg_to_rad(i_deg));
  return a.inverse();
}

/// Piecewise-linear interpolation weights of x on a sorted grid, clamped to its ends.
template <std::size_t N>
std::pair<std::size_t, double> bracket(const std::array<double, N>& grid, double x) {
  if (x <= grid.front()) return {0, 0.0};
  if (x >= grid.back()) return {N - 2, 1.0};
  std::size_t k = 0;
  while (grid[k + 1] <= x) ++k;
  return {k, (x - grid[k]) / (grid[k + 1] - grid[k])};
}

/// The table's matrix at (t, J) from the closed form alone: C* at the four neighbouring grid
/// points, interpolated linearly in inclination, then in temperature.
Eigen::Matrix3d predicted_matrix(const ThermalSensor& sensor, double t_c, double j_deg) {
  const auto [ki, v] = bracket(kInclinations, j_deg);
  const auto row = [&](double temperature_c) {
    const AffineSensor s = sensor.at(temperature_c);
    return Eigen::Matrix3d((1 - v) * exact_correction(s, kInclinations[ki]) +
                           v * exact_correction(s, kInclinations[ki + 1]));
  };
  const auto [kt, w] = bracket(kTemperatures, t_c);
  return (1 - w) * row(kTemperatures[kt]) + w * row(kTemperatures[kt + 1]);
}

}  // namespace

TEMPLATE_TEST_CASE("TemperatureTable::add keeps rows sorted and refuses mismatches",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const AffineSensor sensor = balcal_test::random_affine_sensor(5, 1.0);
  const auto eabc = [&](S ic) { return calibrated<S>(balcal::eabc_mean_design<S>(ic), sensor); };
  constexpr S nan = std::numeric_limits<S>::quiet_NaN();
  balcal::TemperatureTable<S, 2, 2> t;
  CHECK(t.empty());
  CHECK(t.at(S(25), S(1)).temperature_range == TemperatureRange::empty);
  CHECK(t.add(S(125), S(3), eabc(S(3))) == TemperatureTableStatus::ok);
  CHECK(t.add(S(25), S(3), eabc(S(3))) == TemperatureTableStatus::ok);
  CHECK(t.add(S(25), S(1), eabc(S(1))) == TemperatureTableStatus::ok);
  CHECK(t.add(S(25), S(1), eabc(S(1))) == TemperatureTableStatus::duplicate_calibration);
  CHECK(t.add(S(25), S(2), eabc(S(2))) == TemperatureTableStatus::inclinations_full);
  CHECK(t.add(S(75), S(2), eabc(S(2))) == TemperatureTableStatus::temperatures_full);
  CHECK(t.add(nan, S(2), eabc(S(2))) == TemperatureTableStatus::non_finite_temperature);
  CHECK(t.add(S(125), nan, eabc(S(2))) == TemperatureTableStatus::non_finite_inclination);
  CHECK(t.add(S(125), S(1), calibrated<S>(balcal::eabc_design<S>(S(1)), sensor)) ==
        TemperatureTableStatus::mismatched_correction);
  REQUIRE(t.size() == 2);
  CHECK(t.temperature_c(0) == S(25));
  CHECK(t.temperature_c(1) == S(125));
  CHECK(t.row(0).size() == 2);
  CHECK(t.row(1).size() == 1);
  CHECK(t.mid_inclination_deg() == S(2));
  CHECK_FALSE(t.independent_of_inclination());
  for (const TemperatureTableStatus s :
       {TemperatureTableStatus::ok, TemperatureTableStatus::duplicate_calibration,
        TemperatureTableStatus::temperatures_full})
    CHECK(std::string(balcal::to_string(s)) != "unknown");
}

TEMPLATE_TEST_CASE("solve(table, M, t) is exact at every calibration temperature and inclination",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    const Table<S> table = table_of<S>(which, sensor);
    for (const double tc : kTemperatures) {
      const AffineSensor at_t = sensor.at(tc);
      for (const double ic : kInclinations) {
        S worst_di = 0;
        S worst_dt = 0;
        for (int k = 0; k < 72; ++k) {
          const S tf = S(5) * static_cast<S>(k);  // quadrant boundaries included
          const Vector3<S> m = at_t.reading_deg<S>(static_cast<S>(ic), tf);
          const balcal::TemperatureTableAttitude<S> a = balcal::solve(table, m, S(tc));
          REQUIRE(a.status == balcal::AttitudeStatus::ok);
          CHECK(a.converged);
          CHECK(a.temperature_range == TemperatureRange::inside);
          CHECK(a.temperature_used_c == S(tc));
          worst_di = std::max(worst_di, std::abs(a.inclination_deg - static_cast<S>(ic)));
          worst_dt = std::max(worst_dt, std::abs(balcal::toolface_error_deg(a.toolface_deg, tf)));
        }
        INFO("design " << which << " at " << tc << " °C, " << ic << " deg: dI " << worst_di
                       << ", dT " << worst_dt);
        // As solve(CorrectionTable): float's solved I is off by its rounding, which moves the
        // matrices by that fraction of an inclination spacing.
        const S tol = std::is_same_v<S, float> ? S(5e-4) : S(1e-9);
        CHECK(worst_di <= tol);
        CHECK(worst_dt <= tol);
      }
    }
  }
}

TEMPLATE_TEST_CASE("at a calibration temperature the table is that row's bit for bit",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(3, 1.0);
  const Table<S> table = table_of<S>(3, sensor);
  for (int k = 0; k < table.size(); ++k) {
    for (const S j : {S(0.3), S(1.7), S(3.006), S(12), S(45)}) {
      const auto c = table.at(table.temperature_c(k), j);
      const auto row = table.row(k).at(j);
      CHECK(c.temperature_range == TemperatureRange::inside);
      CHECK(c.weight == S(0));
      CHECK(c.range == row.range);
      for (int g = 0; g < c.correction.group_count(); ++g)
        CHECK(
            (c.correction.group_matrix(g).array() == row.correction.group_matrix(g).array()).all());
    }
  }
}

TEMPLATE_TEST_CASE("between the calibration temperatures the error is the closed form's",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  double largest_error = 0;
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    const Table<S> table = table_of<S>(which, sensor);
    for (const double tc : {40.0, 50.0, 90.0, 100.0, 137.5, 149.0}) {
      const AffineSensor at_t = sensor.at(tc);
      for (const double i_deg : {0.612, 1.6, 3.006, 17.5}) {
        for (const double t_deg : {0.0, 37.0, 90.0, 181.0, 300.0}) {
          const Eigen::Vector3d g = balcal::gravity_vector_deg(i_deg, t_deg);
          const Vector3<S> m = at_t.reading<S>(g.cast<S>());
          // At a fixed interpolation inclination J (the true I and a point 1° off).
          for (const double j_deg : {i_deg, i_deg + 1.0}) {
            const auto c = table.at(static_cast<S>(tc), static_cast<S>(j_deg));
            REQUIRE(c.temperature_range == TemperatureRange::inside);
            const Eigen::Vector3d got = c.correction.apply(m).template cast<double>();
            const Eigen::Vector3d want =
                predicted_matrix(sensor, tc, j_deg) * m.template cast<double>();
            INFO("design " << which << ", " << tc << " °C, I " << i_deg << ", T " << t_deg << ", J "
                           << j_deg);
            CHECK((got - want).norm() <= (std::is_same_v<S, float> ? 2e-6 : 1e-12));
            if (j_deg == i_deg) largest_error = std::max(largest_error, (want - g).norm());
          }
          // solve(): the attitude of the closed form at its own last interpolation point.
          const balcal::TemperatureTableAttitude<S> a = balcal::solve(table, m, S(tc));
          REQUIRE(a.status == balcal::AttitudeStatus::ok);
          CHECK(a.converged);
          const auto want = balcal::solve_attitude_deg(
              Eigen::Vector3d(predicted_matrix(sensor, tc, double(a.interpolated_at_deg)) *
                              m.template cast<double>()));
          const S tol = std::is_same_v<S, float> ? S(5e-4) : S(1e-9);
          CHECK(std::abs(a.inclination_deg - static_cast<S>(want.inclination_deg)) <= tol);
          CHECK(std::abs(balcal::toolface_error_deg(a.toolface_deg,
                                                    static_cast<S>(want.toolface_deg))) <= tol);
        }
      }
    }
  }
  // Not vacuous: the temperature interpolation error is far above the tolerances.
  CHECK(largest_error > 1e-4);
}

TEST_CASE("the error between calibration temperatures is h²/8·C''(t)·M at the midpoint",
          "[temperature_table]") {
  // Linear interpolation of C*(t) between T_j and T_{j+1} = T_j + h misses it at the midpoint by
  // δC = (h²/8)·C*''(t) + O(h⁴): the corrected reading is off by δG = δC·M. C*'' here by central
  // differences of the closed form (step 0.5 °C), independently of the table.
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  const Table<double> table = table_of<double>(3, sensor);
  for (std::size_t k = 0; k + 1 < kTemperatures.size(); ++k) {
    const double h = kTemperatures[k + 1] - kTemperatures[k];
    const double mid = kTemperatures[k] + h / 2;
    for (const double ic : kInclinations) {
      const auto c_exact = [&](double t) { return exact_correction(sensor.at(t), ic); };
      const double d = 0.5;
      const Eigen::Matrix3d second =
          (c_exact(mid + d) - 2 * c_exact(mid) + c_exact(mid - d)) / (d * d);
      for (const double t_deg : {10.0, 135.0, 250.0}) {
        const Eigen::Vector3d g = balcal::gravity_vector_deg(ic, t_deg);
        const Eigen::Vector3d m = sensor.at(mid).reading<double>(g);
        const Eigen::Vector3d err = table.at(mid, ic).correction.apply(m) - g;
        const Eigen::Vector3d derived = h * h / 8 * second * m;
        INFO("between " << kTemperatures[k] << " and " << kTemperatures[k + 1] << " °C, I " << ic
                        << ", T " << t_deg << ": |δG| " << err.norm() << ", h²/8 form "
                        << derived.norm());
        CHECK(err.norm() > 1e-5);  // far above rounding
        // The remainder (third and fourth derivatives): measured below 0.5 % of the leading term.
        CHECK((err - derived).norm() <= 0.005 * derived.norm());
      }
    }
  }
}

TEMPLATE_TEST_CASE("outside the calibrated temperatures the table clamps and says so",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 1.0);
  const Table<S> table = table_of<S>(3, sensor);  // EABC
  const Vector3<S> m = sensor.at(0.0).reading_deg<S>(S(2), S(45));

  const auto cold = balcal::solve(table, m, S(0));
  CHECK(cold.temperature_range == TemperatureRange::clamped_below);
  CHECK(cold.temperature_used_c == S(25));
  const auto at_25 = balcal::solve(table.row(0), m);
  CHECK(cold.inclination_deg == at_25.inclination_deg);
  CHECK(cold.toolface_deg == at_25.toolface_deg);
  CHECK(cold.range == at_25.range);

  const auto hot = balcal::solve(table, m, S(175));
  CHECK(hot.temperature_range == TemperatureRange::clamped_above);
  CHECK(hot.temperature_used_c == S(150));
  CHECK(hot.toolface_deg == balcal::solve(table.row(3), m).toolface_deg);
  CHECK(balcal::solve(table, m, S(150)).temperature_range == TemperatureRange::inside);
  CHECK(balcal::solve(table, m, S(25)).temperature_range == TemperatureRange::inside);

  // Inclination clamping is still reported beside the temperature's.
  const auto steep = balcal::solve(table, sensor.at(100.0).reading_deg<S>(S(40), S(10)), S(100));
  CHECK(steep.range == TableRange::clamped_above);
  CHECK(steep.temperature_range == TemperatureRange::inside);

  for (const S bad : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()}) {
    const auto a = balcal::solve(table, m, bad);
    CHECK(a.temperature_range == TemperatureRange::non_finite);
    CHECK(a.status == balcal::AttitudeStatus::non_finite_input);
    CHECK_FALSE(a.inclination_valid());
    CHECK(std::isnan(a.toolface_deg));
    CHECK(a.passes == 0);
    CHECK(table.at(bad, S(2)).temperature_range == TemperatureRange::non_finite);
  }
  CHECK(std::string(balcal::to_string(TemperatureRange::clamped_above)) == "clamped above");

  // The uncompensated tool: the 25 °C row used at 150 °C loses what the table recovers.
  const Vector3<S> hot_m = sensor.at(150.0).reading_deg<S>(S(3.006), S(45));
  const auto compensated = balcal::solve(table, hot_m, S(150));
  const auto uncompensated = balcal::solve(table, hot_m, S(25));
  CHECK(std::abs(balcal::toolface_error_deg(compensated.toolface_deg, S(45))) <
        (std::is_same_v<S, float> ? S(5e-4) : S(1e-9)));
  CHECK(std::abs(balcal::toolface_error_deg(uncompensated.toolface_deg, S(45))) > S(0.1));
}

TEMPLATE_TEST_CASE("a temperature table of one temperature is its inclination table",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(9, 1.0);
  balcal::TemperatureTable<S, 3, 3> t;
  const S ic = S(1.5);
  REQUIRE(t.add(S(60), ic, calibrated<S>(balcal::eabc_design<S>(ic), sensor.at(60.0))) ==
          TemperatureTableStatus::ok);
  CHECK(t.independent_of_inclination());
  const Vector3<S> m = sensor.at(60.0).reading_deg<S>(S(1.5), S(123));
  for (const S tc : {S(20), S(60), S(100)}) {
    const auto a = balcal::solve(t, m, tc);
    CHECK(a.passes == 1);
    CHECK(a.converged);
    CHECK(std::abs(balcal::toolface_error_deg(a.toolface_deg, S(123))) <=
          balcal_test::Tol<S>::affine_deg);
  }
}

// ---------------------------------------------------------------------------------------------
// The least-squares polynomial fit in temperature (use_polynomial).

namespace {

/// The least-squares polynomial of degree `degree` through (t_j, y_j), evaluated at t: solved
/// independently of the table, by Eigen's complete orthogonal decomposition of the Vandermonde
/// matrix in raw temperatures (°C, no centring or scaling).
double least_squares_at(const std::vector<double>& t, const std::vector<double>& y, int degree,
                        double at) {
  Eigen::MatrixXd v(static_cast<Eigen::Index>(t.size()), degree + 1);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(t.size()));
  for (std::size_t j = 0; j < t.size(); ++j) {
    const auto row = static_cast<Eigen::Index>(j);
    for (int k = 0; k <= degree; ++k) v(row, k) = std::pow(t[j], k);
    rhs(row) = y[j];
  }
  const Eigen::VectorXd c = v.completeOrthogonalDecomposition().solve(rhs);
  double sum = 0;
  for (int k = 0; k <= degree; ++k) sum += c(k) * std::pow(at, k);
  return sum;
}

}  // namespace

TEMPLATE_TEST_CASE("use_polynomial refuses a degree the rows cannot carry", "[temperature_table]",
                   float, double) {
  using S = TestType;
  using balcal::TemperatureFitStatus;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  Table<S> table = table_of<S>(3, sensor);  // 4 temperatures
  CHECK(table.polynomial_degree() == 0);
  CHECK(table.use_polynomial(0) == TemperatureFitStatus::degree_out_of_range);
  CHECK(table.use_polynomial(4) == TemperatureFitStatus::degree_out_of_range);
  CHECK(table.polynomial_degree() == 0);
  CHECK(table.use_polynomial(3) == TemperatureFitStatus::ok);
  CHECK(table.polynomial_degree() == 3);
  table.use_piecewise_linear();
  CHECK(table.polynomial_degree() == 0);

  Table<S> two;
  const AffineSensor at_25 = sensor.at(25.0);
  REQUIRE(two.add(S(25), S(2), calibrated<S>(balcal_test::table_design<S>(3, S(2)), at_25)) ==
          TemperatureTableStatus::ok);
  CHECK(two.use_polynomial(1) == TemperatureFitStatus::too_few_temperatures);
  const AffineSensor at_90 = sensor.at(90.0);
  REQUIRE(two.add(S(90), S(2), calibrated<S>(balcal_test::table_design<S>(3, S(2)), at_90)) ==
          TemperatureTableStatus::ok);
  CHECK(two.use_polynomial(2) == TemperatureFitStatus::too_few_temperatures);
  CHECK(two.polynomial_degree() == 0);  // left as it was
  CHECK(two.use_polynomial(1) == TemperatureFitStatus::ok);
  for (const TemperatureFitStatus s :
       {TemperatureFitStatus::ok, TemperatureFitStatus::degree_out_of_range,
        TemperatureFitStatus::too_few_temperatures})
    CHECK(std::string(balcal::to_string(s)) != "unknown");
}

TEMPLATE_TEST_CASE("the polynomial fit is the least-squares fit of every matrix element",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  for (int which = 0; which < balcal_test::table_design_count; ++which) {
    for (int degree = 1; degree <= 3; ++degree) {
      Table<S> table = table_of<S>(which, sensor);
      REQUIRE(table.use_polynomial(degree) == balcal::TemperatureFitStatus::ok);
      for (const double tc : {25.0, 40.0, 87.5, 125.0, 149.0}) {
        std::array<S, 6> weights{};
        table.polynomial().weights(static_cast<S>(tc), weights);
        S weight_sum = 0;
        for (int j = 0; j < table.size(); ++j) weight_sum += weights[static_cast<std::size_t>(j)];
        CHECK(std::abs(weight_sum - S(1)) <= (std::is_same_v<S, float> ? S(1e-5) : S(1e-13)));
        for (const double j_deg : {0.612, 2.0, 17.5}) {
          const auto c = table.at(static_cast<S>(tc), static_cast<S>(j_deg));
          REQUIRE(c.temperature_range == TemperatureRange::inside);
          const balcal::Correction<S>& got = c.correction;
          for (int g = 0; g < std::max(1, got.group_count()); ++g) {
            const auto element = [&](const balcal::Correction<S>& k, int r, int col) {
              return static_cast<double>(got.group_count() > 0 ? k.group_matrix(g)(r, col)
                                                               : k.matrix()(r, col));
            };
            double worst = 0;
            for (int r = 0; r < 3; ++r) {
              for (int col = 0; col < 3; ++col) {
                std::vector<double> t;
                std::vector<double> y;
                for (int k = 0; k < table.size(); ++k) {
                  t.push_back(static_cast<double>(table.temperature_c(k)));
                  y.push_back(element(table.row(k).at(static_cast<S>(j_deg)).correction, r, col));
                }
                worst = std::max(
                    worst, std::abs(element(got, r, col) - least_squares_at(t, y, degree, tc)));
              }
            }
            INFO("design " << which << ", degree " << degree << ", " << tc << " °C, J " << j_deg
                           << ", group " << g);
            CHECK(worst <= (std::is_same_v<S, float> ? 2e-6 : 1e-13));
          }
        }
      }
    }
  }
}

TEMPLATE_TEST_CASE("a polynomial through as many rows as coefficients passes through them",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  Table<S> table = table_of<S>(3, sensor);  // 4 temperatures, degree 3: interpolation
  REQUIRE(table.use_polynomial(3) == balcal::TemperatureFitStatus::ok);
  for (const double tc : kTemperatures) {
    const AffineSensor at_t = sensor.at(tc);
    for (const double ic : kInclinations) {
      S worst = 0;
      for (int k = 0; k < 72; ++k) {
        const S tf = S(5) * static_cast<S>(k);
        const auto a = balcal::solve(table, at_t.reading_deg<S>(static_cast<S>(ic), tf), S(tc));
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        worst = std::max(worst, std::abs(balcal::toolface_error_deg(a.toolface_deg, tf)));
      }
      INFO(tc << " °C, " << ic << " deg: dT " << worst);
      CHECK(worst <= (std::is_same_v<S, float> ? S(5e-4) : S(1e-9)));
    }
  }
}

TEMPLATE_TEST_CASE("the polynomial fit clamps outside the calibrated temperatures",
                   "[temperature_table]", float, double) {
  using S = TestType;
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 1.0);
  Table<S> table = table_of<S>(3, sensor);
  REQUIRE(table.use_polynomial(2) == balcal::TemperatureFitStatus::ok);
  const Vector3<S> m = sensor.at(0.0).reading_deg<S>(S(2), S(45));
  const auto cold = balcal::solve(table, m, S(-20));
  CHECK(cold.temperature_range == TemperatureRange::clamped_below);
  CHECK(cold.temperature_used_c == S(25));
  CHECK(cold.toolface_deg == balcal::solve(table, m, S(25)).toolface_deg);
  const auto hot = balcal::solve(table, m, S(300));
  CHECK(hot.temperature_range == TemperatureRange::clamped_above);
  CHECK(hot.toolface_deg == balcal::solve(table, m, S(150)).toolface_deg);
  CHECK(balcal::solve(table, m, std::numeric_limits<S>::quiet_NaN()).temperature_range ==
        TemperatureRange::non_finite);
}

TEST_CASE("a polynomial fit follows a curved sensor between the rows; add() refits",
          "[temperature_table]") {
  // The sensor's K and b are quadratic in t, so C*(t) is smooth and curved: between the rows the
  // piecewise-linear table misses it by h²/8·C*'' (above), a cubic through the same four rows by
  // the cubic's remainder, orders of magnitude less. Held-out temperatures between every pair of
  // rows, each inclination of the rows, the table's corrected reading against gravity.
  const ThermalSensor sensor = balcal_test::random_thermal_sensor(7, 2.5);
  Table<double> linear = table_of<double>(3, sensor);
  Table<double> cubic = linear;
  REQUIRE(cubic.use_polynomial(3) == balcal::TemperatureFitStatus::ok);
  double worst_linear = 0;
  double worst_cubic = 0;
  for (const double tc : {37.5, 50.0, 62.5, 100.0, 112.0, 137.5, 143.0}) {
    for (const double ic : kInclinations) {
      for (const double t_deg : {10.0, 135.0, 250.0}) {
        const Eigen::Vector3d g = balcal::gravity_vector_deg(ic, t_deg);
        const Eigen::Vector3d m = sensor.at(tc).reading<double>(g);
        worst_linear = std::max(worst_linear, (linear.at(tc, ic).correction.apply(m) - g).norm());
        worst_cubic = std::max(worst_cubic, (cubic.at(tc, ic).correction.apply(m) - g).norm());
      }
    }
  }
  INFO("worst |δG|: piecewise linear " << worst_linear << " g, cubic " << worst_cubic << " g");
  CHECK(worst_linear > 1e-5);
  CHECK(worst_cubic < worst_linear / 100);

  // A fit chosen before the rows are added is refitted by add(): bit for bit the fit made after.
  Table<double> refitted;
  REQUIRE(refitted.add(25.0, 3.006, linear.row(0).correction(1)) == TemperatureTableStatus::ok);
  REQUIRE(refitted.add(75.0, 3.006, linear.row(1).correction(1)) == TemperatureTableStatus::ok);
  REQUIRE(refitted.use_polynomial(1) == balcal::TemperatureFitStatus::ok);
  REQUIRE(refitted.add(150.0, 3.006, linear.row(3).correction(1)) == TemperatureTableStatus::ok);
  Table<double> after;
  for (const int k : {0, 1, 3})
    REQUIRE(after.add(kTemperatures[static_cast<std::size_t>(k)], 3.006,
                      linear.row(k).correction(1)) == TemperatureTableStatus::ok);
  REQUIRE(after.use_polynomial(1) == balcal::TemperatureFitStatus::ok);
  for (const double tc : {30.0, 100.0, 149.0}) {
    const auto a = refitted.at(tc, 3.006).correction.group_matrix(0);
    const auto b = after.at(tc, 3.006).correction.group_matrix(0);
    CHECK((a.array() == b.array()).all());
  }
}
