// The session kernel (session_kernels.hpp) for x86-64-v3 (AVX2, FMA), with -ffp-contract=off:
// FMA is there, but no multiply-add may be fused.
#if !defined(__AVX2__) || !defined(__FMA__) || defined(__AVX512F__)
#error \
    "session_avx2.cpp must be built with AVX2 and FMA and without AVX-512 (cmake/BalcalIsa.cmake)"
#endif
#define BALCAL_APP_SESSION_FN simulate_means_avx2
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_avx2
#include "session_impl.hpp"
