// The baseline SIMD set: SSE2 on x86-64 (no FMA, so its bits are the same on every x86-64 CPU),
// the architecture's baseline elsewhere. On x86-64 its flags are pinned to the baseline
// (cmake/BalcalIsa.cmake), whatever CMAKE_CXX_FLAGS asks.
#if defined(__x86_64__) && (defined(__AVX__) || defined(__SSE4_1__) || defined(__FMA__))
#error "solver_sse2.cpp must be built for the x86-64 baseline (balcal_flags_baseline)"
#endif
#define BALCAL_APP_SOLVER_FN batch_solver_sse2
#if defined(__x86_64__)
#define BALCAL_APP_SOLVER_NAME "sse2"
#else
#define BALCAL_APP_SOLVER_NAME "baseline"
#endif
#define BALCAL_APP_SESSION_FN simulate_means_sse2
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_sse2
#include "solver_impl.hpp"
