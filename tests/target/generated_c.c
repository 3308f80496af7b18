/* `balcal calibrate --format c --scalar float` compiled as C99 for the Cortex-M4F (and for the
   host, tests/target/firmware_tests.cmake): the header must compile with -Wdouble-promotion
   -Werror and bring no double arithmetic into the image; its applier on one reading. */
#include BALCAL_TARGET_GENERATED_C

#include "generated_applier.h"

balcal_generated_result balcal_generated_c_run(const float m[3]) {
  balcal_generated_result r;
  float c[balcal_cal_GROUP_COUNT][3][3], mean[3][3], corrected[3];
  /* The first pass's matrices, at the middle of the table, as balcal_cal_solve computes it. */
  const float mid =
      balcal_cal_inclinations_deg[0] +
      (balcal_cal_inclinations_deg[balcal_cal_SET_COUNT - 1] - balcal_cal_inclinations_deg[0]) / 2;
  const balcal_cal_attitude a = balcal_cal_solve(m);
  (void)balcal_cal_correction_at(mid, c, mean);
  balcal_cal_apply(c, mean, m, corrected);
  BALCAL_GENERATED_RESULT_OF(r, a, corrected);
  return r;
}

void balcal_generated_c_solve(const float m[3], float* inclination_deg, float* toolface_deg,
                              int* status) {
  const balcal_cal_attitude a = balcal_cal_solve(m);
  *inclination_deg = a.inclination_deg;
  *toolface_deg = a.toolface_deg;
  *status = a.status;
}
