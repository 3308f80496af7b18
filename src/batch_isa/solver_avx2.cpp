// The batch solver for x86-64-v3 (AVX2, FMA); flags from cmake/BalcalIsa.cmake.
#if !defined(__AVX2__) || !defined(__FMA__) || defined(__AVX512F__)
#error "solver_avx2.cpp must be built with AVX2 and FMA and without AVX-512 (cmake/BalcalIsa.cmake)"
#endif
#define BALCAL_APP_SOLVER_FN batch_solver_avx2
#define BALCAL_APP_SOLVER_NAME "avx2"
#define BALCAL_APP_SESSION_FN simulate_means_avx2
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_avx2
#include "solver_impl.hpp"
