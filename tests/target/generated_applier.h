/* The appliers of the generated firmware headers (`balcal calibrate --format cpp|c --scalar
   float`) on one reading, compiled for the Cortex-M4F (target_main.cpp) and for the host
   (host_cases.cpp), which compares the two. C99 and C++. Two headers per format, each in a
   source of its own (so that a size image holds one): a table over inclination (`solve(m)`,
   namespace or prefix balcal_cal; tests/target/generated_cpp.cpp, generated_c.c) and a table
   over temperature x inclination (`solve(m, temperature_c)`, written with --name
   balcal_cal_temperature; generated_temperature_cpp.cpp, generated_temperature_c.c). */
#ifndef BALCAL_TARGET_GENERATED_APPLIER_H
#define BALCAL_TARGET_GENERATED_APPLIER_H

/* One reading through a generated header: solve() of the raw reading (the table's iteration)
   and, as for balcal's tables in firmware_cases.hpp, the first pass's corrected vector (the
   matrices at the table's middle inclination, START_INCLINATION_DEG over temperature, and at
   the reading's temperature, the rule applied; at a non-finite temperature, which has no
   matrices, the zero vector). */
typedef struct {
  float corrected[3];
  float inclination_deg;
  float toolface_deg;
  int status; /* STATUS_*: the AttitudeStatus values */
  int range;  /* RANGE_*: the TableRange values */
  int passes;
  int converged;
  int temperature_range; /* TEMPERATURE_*: the TemperatureRange values; 0 without temperature */
} balcal_generated_result;

/* Fills balcal_generated_result `r` from a generated header's attitude `a` (the struct solve()
   returns, of either header: inclination_deg, toolface_deg, status, range, passes, converged)
   and the first pass's corrected vector `v`; temperature_range 0 (a header over temperature
   sets its own). */
#define BALCAL_GENERATED_RESULT_OF(r, a, v)                 \
  do {                                                      \
    int k_;                                                 \
    for (k_ = 0; k_ < 3; ++k_) (r).corrected[k_] = (v)[k_]; \
    (r).inclination_deg = (a).inclination_deg;              \
    (r).toolface_deg = (a).toolface_deg;                    \
    (r).status = (a).status;                                \
    (r).range = (a).range;                                  \
    (r).passes = (a).passes;                                \
    (r).converged = (a).converged;                          \
    (r).temperature_range = 0;                              \
  } while (0)

#ifdef __cplusplus
extern "C" {
#endif
/* The headers of --format cpp (namespaces balcal_cal and balcal_cal_temperature). */
balcal_generated_result balcal_generated_cpp_run(const float m[3]);
balcal_generated_result balcal_generated_temperature_cpp_run(const float m[3], float temperature_c);
/* solve() alone: the entry points whose size and stack are measured. */
void balcal_generated_cpp_solve(const float m[3], float* inclination_deg, float* toolface_deg,
                                int* status);
void balcal_generated_temperature_cpp_solve(const float m[3], float temperature_c,
                                            float* inclination_deg, float* toolface_deg,
                                            int* status);
/* The headers of --format c (prefixes balcal_cal_ and balcal_cal_temperature_). */
balcal_generated_result balcal_generated_c_run(const float m[3]);
balcal_generated_result balcal_generated_temperature_c_run(const float m[3], float temperature_c);
void balcal_generated_c_solve(const float m[3], float* inclination_deg, float* toolface_deg,
                              int* status);
void balcal_generated_temperature_c_solve(const float m[3], float temperature_c,
                                          float* inclination_deg, float* toolface_deg, int* status);
#ifdef __cplusplus
}
#endif

#endif /* BALCAL_TARGET_GENERATED_APPLIER_H */
