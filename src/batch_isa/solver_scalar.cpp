// The batch solver for the scalar fallback (BALCAL_BATCH_SIMD=0); flags from src/CMakeLists.txt.
#define BALCAL_BATCH_SIMD 0
#define BALCAL_APP_SOLVER_FN batch_solver_scalar
#define BALCAL_APP_SOLVER_NAME "scalar"
#define BALCAL_APP_SESSION_FN simulate_means_scalar_set
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_scalar_set
#include "solver_impl.hpp"
