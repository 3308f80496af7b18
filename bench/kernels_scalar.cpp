// Batch kernels for scalar (flags set in bench/CMakeLists.txt).
#define BALCAL_BATCH_SIMD 0
#define BALCAL_BENCH_KERNELS_FN kernels_scalar
#define BALCAL_BENCH_KERNELS_NAME "scalar"
#include "kernels_impl.hpp"
