/// \file generated_temperature_cpp.cpp
/// `balcal calibrate --format cpp --scalar float --name balcal_cal_temperature` of data of
/// several temperatures (a table over temperature × inclination) compiled for the Cortex-M4F
/// (and for the host, tests/target/firmware_tests.cmake): the header must compile with
/// -Wdouble-promotion -Werror and bring no double arithmetic into the image; its applier on one
/// reading at one temperature.

#include BALCAL_TARGET_GENERATED_TEMPERATURE_CPP

#include "generated_applier.h"

// The cases' temperatures (firmware_cases.hpp, solve_temperatures_c) lie below, on, between and
// above the grid the header is calibrated at (firmware_tests.cmake).
static_assert(balcal_cal_temperature::TEMPERATURE_COUNT == 3 &&
                  balcal_cal_temperature::temperatures_c[0] == 25.0f &&
                  balcal_cal_temperature::temperatures_c[1] == 85.0f &&
                  balcal_cal_temperature::temperatures_c[2] == 150.0f,
              "the generated header over temperature is not calibrated at 25, 85 and 150 degC");

extern "C" balcal_generated_result balcal_generated_temperature_cpp_run(const float m[3],
                                                                        float temperature_c) {
  namespace cal = balcal_cal_temperature;
  balcal_generated_result r;
  float c[cal::GROUP_COUNT][3][3];
  float mean[3][3];
  float corrected[3] = {0, 0, 0};
  const cal::attitude a = cal::solve(m, temperature_c);
  // The first pass's matrices, at START_INCLINATION_DEG and the located temperature, as
  // cal::solve computes them (a non-finite temperature has none).
  if (std::isfinite(temperature_c)) {
    int lower = 0;
    float weight = 0;
    (void)cal::locate_temperature(temperature_c, &lower, &weight);
    (void)cal::correction_at(lower, weight, cal::START_INCLINATION_DEG, c, mean);
    cal::apply(c, mean, m, corrected);
  }
  BALCAL_GENERATED_RESULT_OF(r, a, corrected);
  r.temperature_range = a.temperature_range;
  return r;
}

extern "C" void balcal_generated_temperature_cpp_solve(const float m[3], float temperature_c,
                                                       float* inclination_deg, float* toolface_deg,
                                                       int* status) {
  const balcal_cal_temperature::attitude a = balcal_cal_temperature::solve(m, temperature_c);
  *inclination_deg = a.inclination_deg;
  *toolface_deg = a.toolface_deg;
  *status = a.status;
}
