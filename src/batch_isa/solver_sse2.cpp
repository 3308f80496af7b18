// The batch solver for the x86-64 baseline (SSE2); flags from src/CMakeLists.txt.
#define BALCAL_APP_SOLVER_FN batch_solver_sse2
#define BALCAL_APP_SOLVER_NAME "sse2"
#include "solver_impl.hpp"
