// The session kernel (session_kernels.hpp) for the baseline SIMD set: SSE2 on x86-64, the
// architecture's baseline elsewhere; flags as solver_sse2.cpp's, with -ffp-contract=off.
#if defined(__x86_64__) && (defined(__AVX__) || defined(__SSE4_1__) || defined(__FMA__))
#error "session_sse2.cpp must be built for the x86-64 baseline (balcal_flags_baseline)"
#endif
#define BALCAL_APP_SESSION_FN simulate_means_sse2
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_sse2
#include "session_impl.hpp"
