// The batch solver for -march=x86-64-v4 (AVX-512); flags from src/CMakeLists.txt.
#define BALCAL_APP_SOLVER_FN batch_solver_avx512
#define BALCAL_APP_SOLVER_NAME "avx512"
#include "solver_impl.hpp"
