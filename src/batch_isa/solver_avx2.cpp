// The batch solver for -march=x86-64-v3 (AVX2, FMA); flags from src/CMakeLists.txt.
#define BALCAL_APP_SOLVER_FN batch_solver_avx2
#define BALCAL_APP_SOLVER_NAME "avx2"
#include "solver_impl.hpp"
