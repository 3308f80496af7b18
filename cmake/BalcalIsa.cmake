# Flags of the instruction sets the batch kernels are compiled for, once per set, in the app
# (src/batch_isa/) and the benchmarks (bench/kernels_*.cpp). Only single source files get them:
# no exported target carries a target flag.
#
#   balcal_isa_kernels  ON when the per-set kernels are built (x86-64 and xsimd found)
#   balcal_flags_avx2   x86-64-v3: AVX2, FMA, BMI1/2
#   balcal_flags_avx512 x86-64-v4: v3 and AVX-512 F/CD/DQ/BW/VL
#   balcal_xsimd_includes  xsimd's include directories (empty when not found)
include_guard(GLOBAL)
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
if(balcal_x86 AND xsimd_FOUND)
  set(balcal_isa_kernels ON)
endif()

# Spelled out for compilers without -march=x86-64-v3.
check_cxx_compiler_flag(-march=x86-64-v3 balcal_has_march_v3)
if(balcal_has_march_v3)
  set(balcal_flags_avx2 -march=x86-64-v3)
  set(balcal_flags_avx512 -march=x86-64-v4)
else()
  set(balcal_flags_avx2 -mavx2 -mfma -mbmi -mbmi2 -mf16c -mlzcnt -mmovbe)
  set(balcal_flags_avx512 ${balcal_flags_avx2} -mavx512f -mavx512cd -mavx512dq -mavx512bw -mavx512vl)
endif()
