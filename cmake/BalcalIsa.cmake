# Flags of the instruction sets the batch kernels are compiled for, once per set, in the app
# (src/batch_isa/) and the benchmarks (bench/kernels_*.cpp). Only single source files get them:
# no exported target carries a target flag. Included once, by the top CMakeLists.txt (its
# variables are then visible in every subdirectory).
#
#   balcal_isa_kernels  ON when the per-set kernels are built (x86-64 and xsimd found)
#   balcal_baseline_simd ON when xsimd is found on another architecture (a baseline SIMD set)
#   balcal_flags_baseline  the x86-64 baseline (SSE2), undoing wider flags of CMAKE_CXX_FLAGS
#   balcal_flags_avx2   x86-64-v3: AVX2, FMA, BMI1/2 (never AVX-512, whatever CMAKE_CXX_FLAGS says)
#   balcal_flags_avx512 x86-64-v4: v3 and AVX-512 F/CD/DQ/BW/VL
#   balcal_xsimd_includes  xsimd's include directories (empty when not found)
include(CheckCXXCompilerFlag)

find_package(xsimd QUIET)
# Debian's xsimd target links an "xtl" library that does not exist (xsimd is header-only): use
# only its include directories.
set(balcal_xsimd_includes "")
if(xsimd_FOUND)
  get_target_property(balcal_xsimd_includes xsimd INTERFACE_INCLUDE_DIRECTORIES)
endif()

set(balcal_x86 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(balcal_x86 ON)
endif()
set(balcal_isa_kernels OFF)
set(balcal_baseline_simd OFF)
if(balcal_x86 AND xsimd_FOUND)
  set(balcal_isa_kernels ON)
elseif(xsimd_FOUND)
  set(balcal_baseline_simd ON)
endif()

# The flags must allow no more than src/cpu_features.hpp checks at run time. GCC checks the
# levels themselves (-march=x86-64-v3/-v4); clang 14 can check only AVX2, FMA, BMI1/2 and the
# AVX-512 subsets, so it gets exactly those.
check_cxx_compiler_flag(-march=x86-64-v3 balcal_has_march_v3)
if(balcal_has_march_v3 AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(balcal_flags_avx2 -march=x86-64-v3 -mno-avx512f)
  set(balcal_flags_avx512 -march=x86-64-v4)
else()
  set(balcal_flags_avx2 -mavx2 -mfma -mbmi -mbmi2 -mno-avx512f)
  set(balcal_flags_avx512 -mavx2 -mfma -mbmi -mbmi2 -mavx512f -mavx512cd -mavx512dq -mavx512bw -mavx512vl)
endif()
# -mno-avx also drops AVX2, FMA and AVX-512; -mno-sse3 drops SSSE3 and SSE4.
set(balcal_flags_baseline -march=x86-64 -mtune=generic -mno-avx -mno-sse3)
