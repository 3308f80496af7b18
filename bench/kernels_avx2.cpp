// Batch kernels for avx2 (flags set in bench/CMakeLists.txt).
#define BALCAL_BENCH_KERNELS_FN kernels_avx2
#define BALCAL_BENCH_KERNELS_NAME "avx2"
#include "kernels_impl.hpp"
