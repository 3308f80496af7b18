// The sector and blend rules (CombineRule::sector, CombineRule::blend; EABC and EABC-blend):
// the sector from signs and edge cross products equals the old toolface definition, the boundary
// convention, the blend's continuity at every quadrant edge, its exactness at the twelve
// calibration positions, and its first-order error model against finite differences. Float and
// double.

#include <algorithm>
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "balcal/balcal.hpp"
#include "balcal/error_model.hpp"
#include "core_test_support.hpp"

namespace {

using balcal::CombineRule;
using balcal::Correction;
using balcal::Design;
using balcal::Vector3;

/// An affine sensor plus a second toolface harmonic of relative size `harmonic` in the horizontal
/// plane, n(g) = harmonic·(gx² − gy², 2·gx·gy, 0)/hypot(gx, gy): an error the balance argument
/// does not absorb, so that the four quadrant matrices differ (like the stand's wobble).
struct HarmonicSensor {
  balcal_test::AffineSensor affine = balcal_test::random_affine_sensor(31, 5.0);
  double harmonic = 0.01;

  template <class S>
  [[nodiscard]] Vector3<S> reading_deg(double inclination_deg, double toolface_deg) const {
    const Eigen::Vector3d g = balcal::gravity_vector_deg(inclination_deg, toolface_deg);
    const double h = std::hypot(g.x(), g.y());
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    if (h > 0) n << g.x() * g.x() - g.y() * g.y(), 2 * g.x() * g.y(), 0;
    if (h > 0) n *= harmonic / h;
    return affine.model.reading(g + n).cast<S>();
  }
};

template <class S>
Correction<S> calibrated(const Design<S>& d, const HarmonicSensor& sensor) {
  std::array<Vector3<S>, balcal::max_design_positions> r{};
  for (int i = 0; i < d.position_count; ++i) {
    r[static_cast<std::size_t>(i)] =
        sensor.reading_deg<S>(d.positions[i].inclination_deg, d.positions[i].toolface_deg);
  }
  const auto c = balcal::calibrate(
      d, std::span<const Vector3<S>>(r.data(), static_cast<std::size_t>(d.position_count)));
  REQUIRE(c.ok());
  return *c.correction;
}

/// The largest change of the corrected toolface between readings `step` degrees apart over
/// [from, to], degrees.
template <class S>
double largest_toolface_change(const Correction<S>& c, const HarmonicSensor& sensor, double inc,
                               double from, double to, double step) {
  double largest = 0;
  double previous = NAN;
  const int n = static_cast<int>(std::lround((to - from) / step));
  for (int k = 0; k <= n; ++k) {
    const double t = from + step * k;
    const auto a = balcal::solve_attitude_deg<S>(c.apply(sensor.reading_deg<S>(inc, t)));
    REQUIRE(a.status == balcal::AttitudeStatus::ok);
    const double tf = static_cast<double>(a.toolface_deg);
    if (!std::isnan(previous)) {
      largest = std::max(largest, std::abs(balcal::toolface_error_deg(tf, previous)));
    }
    previous = tf;
  }
  return largest;
}

}  // namespace

TEST_CASE("quadrant_of: the boundary convention (each quadrant closed at its start edge)",
          "[blend][sector]") {
  using balcal::detail::quadrant_of;
  CHECK(quadrant_of(1.0, 0.0) == 0);  // T = 0°
  CHECK(quadrant_of(1.0, -0.0) == 0);
  CHECK(quadrant_of(1.0, 1.0) == 0);
  CHECK(quadrant_of(0.0, 1.0) == 1);  // 90°
  CHECK(quadrant_of(-0.0, 1.0) == 1);
  CHECK(quadrant_of(-1.0, 1.0) == 1);
  CHECK(quadrant_of(-1.0, 0.0) == 2);  // 180°
  CHECK(quadrant_of(-1.0, -0.0) == 2);
  CHECK(quadrant_of(-1.0, -1.0) == 2);
  CHECK(quadrant_of(0.0, -1.0) == 3);  // 270°
  CHECK(quadrant_of(-0.0, -1.0) == 3);
  CHECK(quadrant_of(1.0, -1.0) == 3);
  CHECK(quadrant_of(1e-300, -1.0) == 3);
  CHECK(quadrant_of(-1e-300, -1.0) == 2);
  // The generic edge test gives the same on the axes' edges.
  const std::array<std::array<double, 2>, 4> axes{{{1, 0}, {0, 1}, {-1, 0}, {0, -1}}};
  for (const auto& u : std::array<std::array<double, 2>, 12>{{{1, 0},
                                                              {1, -0.0},
                                                              {1, 1},
                                                              {0, 1},
                                                              {-0.0, 1},
                                                              {-1, 1},
                                                              {-1, 0},
                                                              {-1, -0.0},
                                                              {-1, -1},
                                                              {0, -1},
                                                              {-0.0, -1},
                                                              {1, -1}}}) {
    CHECK(balcal::detail::sector_of_direction<double>(u[0], u[1], axes) == quadrant_of(u[0], u[1]));
  }
}

TEMPLATE_TEST_CASE("sector_of without angles equals the solved toolface's sector off the edges",
                   "[blend][sector]", float, double) {
  using S = TestType;
  const HarmonicSensor sensor;
  // EABC (quadrants from 0°, the sign test), 12 positions from phase 0 (4 sectors from −15°) and
  // 24 sectors (the edge cross products).
  const std::array<Design<S>, 4> designs{
      balcal::eabc_design(S(1.206)), balcal::eabc_blend_design(S(1.206)),
      balcal::equiangular_design(S(2), 12, S(0), 3, CombineRule::sector),
      balcal::equiangular_design(S(2), 72, S(0.5), 3, CombineRule::sector)};
  const double margin_deg = std::is_same_v<S, double> ? 1e-9 : 1e-3;
  for (const Design<S>& d : designs) {
    const Correction<S> c = calibrated(d, sensor);
    CHECK(c.quadrant_sectors() == (d.group_count == 4 && d.sector_origin_deg == S(0)));
    const double width = 360.0 / c.group_count();
    int compared = 0;
    for (const double inc : {0.3, 1.206, 2.0, 30.0, 120.0}) {
      for (int k = 0; k < 3600; ++k) {
        const double t = 0.1 * k + 0.0137;
        const Vector3<S> m = sensor.reading_deg<S>(inc, t);
        const auto a = balcal::solve_attitude_deg<S>(Vector3<S>(c.matrix() * m));
        REQUIRE(a.status == balcal::AttitudeStatus::ok);
        const double q =
            balcal::wrap_deg_360(static_cast<double>(a.toolface_deg) - c.sector_origin_deg()) /
            width;
        const double f = q - std::floor(q);
        if (std::min(f, 1 - f) * width < margin_deg) continue;
        INFO(d.name << " rule " << balcal::to_string(d.rule) << " I " << inc << " T " << t);
        CHECK(c.sector_of(m) == static_cast<int>(std::floor(q)));
        ++compared;
      }
    }
    CHECK(compared > 17000);
  }
}

TEMPLATE_TEST_CASE("EABC-blend: the corrected toolface is continuous at every quadrant edge",
                   "[blend]", float, double) {
  using S = TestType;
  const HarmonicSensor sensor;
  // Float resolves a toolface to about 3e-4° at 1.2° (rounding of C·M): the bound allows for it.
  const double bound = std::is_same_v<S, double> ? 0.0012 : 0.0025;
  for (const double inc : {1.206, 1.998, 3.006, 5.004}) {
    const Correction<S> blend = calibrated(balcal::eabc_blend_design(S(inc)), sensor);
    const Correction<S> sector = calibrated(balcal::eabc_design(S(inc)), sensor);
    for (const double edge : {0.0, 90.0, 180.0, 270.0}) {
      INFO("I " << inc << ", edge " << edge << "°");
      // ±3°: the mean-corrected toolface that chooses the quadrant is within 1° of the truth.
      const double b = largest_toolface_change(blend, sensor, inc, edge - 3, edge + 3, 0.001);
      const double s = largest_toolface_change(sector, sensor, inc, edge - 3, edge + 3, 0.001);
      INFO("largest change per 0.001°: blend " << b << "°, sector " << s << "°");
      CHECK(b < bound);
      CHECK(s > 0.01);  // the sector rule's step: what the blend removes
    }
  }
  if constexpr (std::is_same_v<S, double>) {
    // Near vertical in double too.
    const Correction<S> blend = calibrated(balcal::eabc_blend_design(S(0.612)), sensor);
    for (const double edge : {0.0, 90.0, 180.0, 270.0}) {
      CHECK(largest_toolface_change(blend, sensor, 0.612, edge - 3, edge + 3, 0.001) < bound);
    }
  }
}

TEMPLATE_TEST_CASE("EABC-blend: exact at the twelve calibration positions", "[blend]", float,
                   double) {
  using S = TestType;
  const HarmonicSensor sensor;  // not affine: the quadrant matrices differ
  for (const double ic : {0.612, 1.206, 3.006, 5.004}) {
    const Design<S> d = balcal::eabc_blend_design(S(ic));
    const Correction<S> blend = calibrated(d, sensor);
    const Correction<S> sector = calibrated(balcal::eabc_design(S(ic)), sensor);
    for (int j = 0; j < 12; ++j) {
      const Vector3<S> m =
          sensor.reading_deg<S>(ic, static_cast<double>(d.positions[j].toolface_deg));
      INFO("Ic " << ic << " position " << j);
      const auto w = blend.weights_of(m);
      CHECK(w.group == j / 3);
      CHECK(w.neighbour == -1);
      // Its own quadrant's matrix alone, bit for bit the sector rule's.
      const Vector3<S> g = blend.apply(m);
      CHECK((g.array() == sector.apply(m).array()).all());
      if constexpr (std::is_same_v<S, double>) {
        const auto a = balcal::solve_attitude_deg<S>(g);
        CHECK(std::abs(a.inclination_deg - ic) < 1e-9);
        CHECK(std::abs(balcal::toolface_error_deg(a.toolface_deg, S(d.positions[j].toolface_deg))) <
              1e-9);
      }
    }
    // Affine sensor: exact at every toolface at Ic, in and out of the bands.
    const balcal_test::AffineSensor affine = balcal_test::random_affine_sensor(5, 5.0);
    const auto r = balcal_test::readings_of(d, affine);
    const auto c = balcal::calibrate(d, r.span());
    REQUIRE(c.ok());
    const auto e = balcal_test::sweep_errors(*c.correction, affine, S(ic));
    CHECK(e.not_ok == 0);
    CHECK(e.max_abs_dt_deg < balcal_test::Tol<S>::affine_deg * (std::is_same_v<S, float> ? 40 : 1));
  }
}

TEMPLATE_TEST_CASE("blend weights: ½ on the edge, 0 at the band's border, the band validated",
                   "[blend]", float, double) {
  using S = TestType;
  const HarmonicSensor sensor;
  const Correction<S> c = calibrated(balcal::eabc_blend_design(S(2)), sensor);
  CHECK(c.rule() == CombineRule::blend);
  CHECK(c.blend_half_width_deg() == S(balcal::eabc_blend_half_width_deg));
  // Through matrix()⁻¹ so that matrix()·M has a chosen direction exactly enough.
  const auto weights_at = [&](double toolface_deg) {
    const Vector3<S> u = balcal::gravity_vector_deg(S(2), S(toolface_deg));
    return c.weights_of(Vector3<S>(c.matrix().inverse() * u));
  };
  const double h = balcal::eabc_blend_half_width_deg;
  const double tol = std::is_same_v<S, double> ? 1e-9 : 2e-3;
  for (const double edge : {0.0, 90.0, 180.0, 270.0}) {
    for (const double delta : {-0.8 * h, -0.3 * h, -1e-3, 1e-3, 0.3 * h, 0.8 * h}) {
      INFO("edge " << edge << " delta " << delta);
      const auto w = weights_at(edge + delta);
      const int after = static_cast<int>(edge / 90);
      const int before = (after + 3) % 4;
      CHECK(w.group == (delta > 0 ? after : before));
      CHECK(w.neighbour == (delta > 0 ? before : after));
      const double nu = 0.5 - std::tan(balcal::deg_to_rad(std::abs(delta))) /
                                  (2 * std::tan(balcal::deg_to_rad(h)));
      CHECK(std::abs(double(w.neighbour_weight) - nu) < tol);
    }
    const auto outside = weights_at(edge + 1.02 * h);
    CHECK(outside.neighbour == -1);
    CHECK(outside.neighbour_weight == S(0));
  }
  // The band must lie strictly inside half a sector.
  for (const S bad : {S(0), S(-1), S(45), S(60), std::numeric_limits<S>::quiet_NaN()}) {
    Design<S> d = balcal::eabc_blend_design(S(2));
    d.blend_half_width_deg = bad;
    CHECK(balcal::calibrate(d, balcal_test::readings_of(d, balcal_test::ideal_sensor()).span())
              .status == balcal::CalibrationStatus::invalid_design);
  }
}

TEST_CASE("EABC-blend's first-order model matches finite differences inside the bands",
          "[blend][error_model]") {
  const HarmonicSensor sensor;
  for (const double ic : {0.612, 2.0}) {
    const Design<double> d = balcal::eabc_blend_design(ic);
    std::array<Vector3<double>, 12> r0{};
    for (int j = 0; j < 12; ++j) {
      r0[static_cast<std::size_t>(j)] = sensor.reading_deg<double>(ic, d.positions[j].toolface_deg);
    }
    const auto lin = balcal::linearize_design(d, std::span<const Vector3<double>>(r0));
    REQUIRE(lin.ok());
    const auto& s = *lin.sensitivity;
    int in_band = 0;
    for (const double t : {84.0, 96.0, 183.0, 265.0, 354.0, 7.0}) {
      const Vector3<double> M = sensor.reading_deg<double>(ic, t);
      const auto a = s.attitude_sensitivity(M);
      REQUIRE(a.status == balcal::AttitudeStatus::ok);
      in_band += a.neighbour >= 0;
      const double t_ref = balcal::deg_to_rad(a.solved.toolface_deg);
      const auto attitude = [&](const Vector3<double>& G) {
        const auto x = balcal::solve_attitude_rad<double>(G);
        return Eigen::Vector2d(x.inclination_rad,
                               std::remainder(x.toolface_rad - t_ref, 2 * std::numbers::pi));
      };
      const double step = 1e-6;
      double err = 0;
      double ref = 0;
      for (int j = 0; j < 12; ++j) {
        for (int axis = 0; axis < 3; ++axis) {
          const auto at = [&](double e) {
            std::array<Vector3<double>, 12> r = r0;
            r[static_cast<std::size_t>(j)](axis) += e;
            const auto c = balcal::calibrate(d, std::span<const Vector3<double>>(r));
            return attitude(c.correction->apply(M));
          };
          const Eigen::Vector2d fd = (at(step) - at(-step)) / (2 * step);
          err = std::max(err, (a.calibration[j].col(axis) - fd).cwiseAbs().maxCoeff());
          ref = std::max(ref, fd.cwiseAbs().maxCoeff());
        }
      }
      for (int axis = 0; axis < 3; ++axis) {
        const auto at = [&](double e) {
          return attitude(s.correction().apply(M + e * Vector3<double>::Unit(axis)));
        };
        const Eigen::Vector2d fd = (at(step) - at(-step)) / (2 * step);
        err = std::max(err, (a.evaluation.col(axis) - fd).cwiseAbs().maxCoeff());
        ref = std::max(ref, fd.cwiseAbs().maxCoeff());
      }
      INFO("Ic " << ic << " T " << t << ": neighbour " << a.neighbour << " weight "
                 << a.neighbour_weight << ", relative error " << err / ref);
      CHECK(err / ref < 1e-5);
    }
    CHECK(in_band == 6);
  }
}
