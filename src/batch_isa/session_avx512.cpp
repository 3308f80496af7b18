// The session kernel (session_kernels.hpp) for x86-64-v4 (AVX-512 F/CD/DQ/BW/VL), with
// -ffp-contract=off: FMA is there, but no multiply-add may be fused.
#if !defined(__AVX512F__) || !defined(__AVX512BW__) || !defined(__AVX512VL__) || \
    !defined(__AVX512DQ__)
#error "session_avx512.cpp must be built with AVX-512 F/CD/DQ/BW/VL (cmake/BalcalIsa.cmake)"
#endif
#define BALCAL_APP_SESSION_FN simulate_means_avx512
#define BALCAL_APP_SWEEPS_FN accumulate_sweeps_avx512
#include "session_impl.hpp"
