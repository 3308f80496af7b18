/// \file generated_cpp.cpp
/// `balcal calibrate --format cpp --scalar float` compiled for the Cortex-M4F (and for the host,
/// tests/target/firmware_tests.cmake): the header must compile with -Wdouble-promotion -Werror
/// and bring no double arithmetic into the image; its applier on one reading.

#include BALCAL_TARGET_GENERATED_CPP

#include "generated_applier.h"

extern "C" balcal_generated_result balcal_generated_cpp_run(const float m[3]) {
  namespace cal = balcal_cal;
  balcal_generated_result r;
  float c[cal::GROUP_COUNT][3][3];
  float mean[3][3];
  float corrected[3];
  // The first pass's matrices, at the middle of the table, as cal::solve computes it.
  const float mid = cal::inclinations_deg[0] +
                    (cal::inclinations_deg[cal::SET_COUNT - 1] - cal::inclinations_deg[0]) / 2;
  const cal::attitude a = cal::solve(m);
  (void)cal::correction_at(mid, c, mean);
  cal::apply(c, mean, m, corrected);
  BALCAL_GENERATED_RESULT_OF(r, a, corrected);
  return r;
}

extern "C" void balcal_generated_cpp_solve(const float m[3], float* inclination_deg,
                                           float* toolface_deg, int* status) {
  const balcal_cal::attitude a = balcal_cal::solve(m);
  *inclination_deg = a.inclination_deg;
  *toolface_deg = a.toolface_deg;
  *status = a.status;
}
