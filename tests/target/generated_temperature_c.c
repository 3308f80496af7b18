/* `balcal calibrate --format c --scalar float --temperature-fit poly2 --name
   balcal_cal_temperature` of data of several temperatures (a table over temperature x
   inclination, fitted by a polynomial) compiled as C99 for the Cortex-M4F (and for the host,
   tests/target/firmware_tests.cmake): the header must compile with -Wdouble-promotion -Werror
   and bring no double arithmetic into the image; its applier on one reading at one
   temperature. */
#include BALCAL_TARGET_GENERATED_TEMPERATURE_C

/* The C header over temperature is the polynomial fit's (firmware_tests.cmake: --temperature-fit
   poly2), the C++ header the piecewise-linear one: both appliers run on the target. */
#if !defined(balcal_cal_temperature_TEMPERATURE_POLYNOMIAL_DEGREE) || \
    balcal_cal_temperature_TEMPERATURE_POLYNOMIAL_DEGREE != 2
#error "expected the header of calibrate --temperature-fit poly2"
#endif

#include "generated_applier.h"

balcal_generated_result balcal_generated_temperature_c_run(const float m[3], float temperature_c) {
  balcal_generated_result r;
  float c[balcal_cal_temperature_GROUP_COUNT][3][3], mean[3][3], corrected[3] = {0, 0, 0};
  const balcal_cal_temperature_attitude a = balcal_cal_temperature_solve(m, temperature_c);
  /* The first pass's matrices, at START_INCLINATION_DEG and the located temperature, as
     balcal_cal_temperature_solve computes them (a non-finite temperature has none). */
  if (isfinite(temperature_c)) {
    float weights[balcal_cal_temperature_TEMPERATURE_COUNT];
    balcal_cal_temperature_temperature_weights(temperature_c, weights);
    (void)balcal_cal_temperature_correction_at(
        weights, balcal_cal_temperature_START_INCLINATION_DEG, c, mean);
    balcal_cal_temperature_apply(c, mean, m, corrected);
  }
  BALCAL_GENERATED_RESULT_OF(r, a, corrected);
  r.temperature_range = a.temperature_range;
  return r;
}

void balcal_generated_temperature_c_solve(const float m[3], float temperature_c,
                                          float* inclination_deg, float* toolface_deg,
                                          int* status) {
  const balcal_cal_temperature_attitude a = balcal_cal_temperature_solve(m, temperature_c);
  *inclination_deg = a.inclination_deg;
  *toolface_deg = a.toolface_deg;
  *status = a.status;
}
