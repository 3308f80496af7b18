// Links the installed headers: EABC-mean on an ideal sensor, float and double.
#include <balcal/balcal.hpp>

#include <array>
#include <cstdio>

template <class Scalar>
int check() {
  const balcal::Design<Scalar> design = balcal::eabc_mean_design<Scalar>(Scalar(1));
  std::array<balcal::Vector3<Scalar>, 12> readings;
  for (int i = 0; i < design.position_count; ++i) {
    const auto& p = design.positions[static_cast<std::size_t>(i)];
    readings[static_cast<std::size_t>(i)] =
        Scalar(5) * balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg);
  }
  const auto result = balcal::calibrate<Scalar>(design, readings);
  if (!result.ok()) return 1;
  const auto a = balcal::solve_attitude_deg<Scalar>(result.correction->apply(readings[0]));
  return a.toolface_valid() ? 0 : 1;
}

int main() {
  const int failures = check<float>() + check<double>();
  std::printf("balcal %s consumer: %s\n", balcal::version_string, failures == 0 ? "ok" : "FAILED");
  return failures;
}
