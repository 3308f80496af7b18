#include <catch2/catch.hpp>

#include "balcal/balcal.hpp"

TEST_CASE("umbrella header compiles and the ideal sensor is exact") {
  const auto g = balcal::gravity_vector_deg(2.0, 30.0);
  const auto a = balcal::solve_attitude_deg<double>(g);
  CHECK(a.status == balcal::AttitudeStatus::ok);
  CHECK(a.inclination_deg == Approx(2.0).margin(1e-12));
  CHECK(a.toolface_deg == Approx(30.0).margin(1e-12));
}
