// Links the installed headers: EABC-mean on an ideal sensor in double, the attitude solve in
// float and double. One scalar type of calibrate() is enough to check the package: its
// instantiation (Eigen's QR, SVD and LU) is most of this test's time, and the tests run both.
#include <balcal/balcal.hpp>

#include <array>
#include <cstdio>

int calibrated() {
  const balcal::Design<double> design = balcal::eabc_mean_design<double>(1.0);
  std::array<balcal::Vector3<double>, 12> readings;
  for (int i = 0; i < design.position_count; ++i) {
    const auto& p = design.positions[static_cast<std::size_t>(i)];
    readings[static_cast<std::size_t>(i)] =
        5.0 * balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg);
  }
  const auto result = balcal::calibrate<double>(design, readings);
  if (!result.ok()) return 1;
  const auto a = balcal::solve_attitude_deg<double>(result.correction->apply(readings[0]));
  return a.toolface_valid() ? 0 : 1;
}

int solved_in_float() {
  const auto a = balcal::solve_attitude_deg<float>(balcal::gravity_vector_deg(2.0f, 30.0f));
  return a.toolface_valid() && a.inclination_deg > 1.99f && a.inclination_deg < 2.01f ? 0 : 1;
}

int main() {
  const int failures = calibrated() + solved_in_float();
  std::printf("balcal %s consumer: %s\n", balcal::version_string, failures == 0 ? "ok" : "FAILED");
  return failures;
}
