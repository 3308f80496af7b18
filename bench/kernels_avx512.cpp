// Batch kernels for avx512 (flags set in bench/CMakeLists.txt).
#define BALCAL_BENCH_KERNELS_FN kernels_avx512
#define BALCAL_BENCH_KERNELS_NAME "avx512"
#include "kernels_impl.hpp"
