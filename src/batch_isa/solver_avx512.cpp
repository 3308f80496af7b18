// The batch solver for x86-64-v4 (AVX-512 F/CD/DQ/BW/VL); flags from cmake/BalcalIsa.cmake.
#if !defined(__AVX512F__) || !defined(__AVX512BW__) || !defined(__AVX512VL__) || \
    !defined(__AVX512DQ__)
#error "solver_avx512.cpp must be built with AVX-512 F/CD/DQ/BW/VL (cmake/BalcalIsa.cmake)"
#endif
#define BALCAL_APP_SOLVER_FN batch_solver_avx512
#define BALCAL_APP_SOLVER_NAME "avx512"
#define BALCAL_APP_SESSION_FN simulate_means_avx512
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_avx512
#include "solver_impl.hpp"
