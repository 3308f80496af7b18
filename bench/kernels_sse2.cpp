// Batch kernels for sse2 (flags set in bench/CMakeLists.txt).
#define BALCAL_BENCH_KERNELS_FN kernels_sse2
#define BALCAL_BENCH_KERNELS_NAME "sse2"
#include "kernels_impl.hpp"
