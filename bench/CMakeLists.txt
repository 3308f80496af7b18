# Google Benchmark binaries, one per concept (issue 5); scripts/bench builds and runs them.
#
# No exported target gets a target flag: the per-instruction-set flags below are set on single
# benchmark source files, and the binaries choose the widest kernels the CPU has at run time
# (kernels.hpp). bench_montecarlo comes with the Monte Carlo engine (bench/README.md).
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

# --- Batch kernels, one translation unit per instruction set -------------------------------
set(balcal_bench_kernel_sources kernels_scalar.cpp)
set(balcal_bench_kernel_defs "")
if(balcal_isa_kernels)
  list(APPEND balcal_bench_kernel_sources kernels_sse2.cpp kernels_avx2.cpp kernels_avx512.cpp)
  list(APPEND balcal_bench_kernel_defs BALCAL_BENCH_HAVE_SSE2 BALCAL_BENCH_HAVE_AVX2 BALCAL_BENCH_HAVE_AVX512)
  set_source_files_properties(kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "${balcal_flags_avx2}")
  set_source_files_properties(kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "${balcal_flags_avx512}")
endif()

add_library(balcal_bench_kernels STATIC ${balcal_bench_kernel_sources})
target_link_libraries(balcal_bench_kernels PUBLIC balcal::balcal Threads::Threads PRIVATE balcal_warnings)
target_include_directories(balcal_bench_kernels SYSTEM PUBLIC ${balcal_xsimd_includes})
target_include_directories(balcal_bench_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# kernels.cpp (run-time choice, baseline flags) is compiled into each binary so that it is linked
# before the per-ISA objects of the static library: for an inline function emitted by several of
# them the linker keeps the first copy, the baseline one (kernels.hpp).
function(balcal_add_benchmark name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE balcal::balcal balcal_core_instances benchmark::benchmark
    Threads::Threads balcal_warnings)
endfunction()

balcal_add_benchmark(bench_solve kernels.cpp)
target_link_libraries(bench_solve PRIVATE balcal_bench_kernels)
target_include_directories(bench_solve PRIVATE ${PROJECT_SOURCE_DIR}/src)  # cpu_features.hpp
target_compile_definitions(bench_solve PRIVATE ${balcal_bench_kernel_defs})
balcal_add_benchmark(bench_calibrate)
balcal_add_benchmark(bench_stats)
if(TARGET balcal_app)
  # The Monte Carlo engine is app code (src/monte_carlo.hpp).
  find_package(fmt REQUIRED)
  balcal_add_benchmark(bench_montecarlo)
  target_link_libraries(bench_montecarlo PRIVATE balcal_app fmt::fmt)
endif()

add_custom_target(balcal_benchmarks DEPENDS bench_solve bench_calibrate bench_stats)
if(TARGET bench_montecarlo)
  add_dependencies(balcal_benchmarks bench_montecarlo)
endif()

# --- Smoke tests: every benchmark runs once, on tiny inputs (no timing is checked) -------------
if(BALCAL_BUILD_TESTS)
  add_test(NAME bench_solve_smoke
           COMMAND bench_solve "--benchmark_filter=(/N:1000/|^isa/.*/N:100000/)" --benchmark_min_time=0)
  add_test(NAME bench_calibrate_smoke COMMAND bench_calibrate --benchmark_min_time=0)
  add_test(NAME bench_stats_smoke COMMAND bench_stats --benchmark_min_time=0)
  # In the Release half of scripts/test (the top CMakeLists.txt): benchmarks are not built with
  # the sanitizers.
  balcal_release_check(bench_solve_smoke bench_solve)
  balcal_release_check(bench_calibrate_smoke bench_calibrate)
  balcal_release_check(bench_stats_smoke bench_stats)
  if(TARGET bench_montecarlo)
    add_test(NAME bench_montecarlo_smoke COMMAND bench_montecarlo --benchmark_min_time=0 --trials=4)
    balcal_release_check(bench_montecarlo_smoke bench_montecarlo)
  endif()

  # tests/test_batch.cpp again with the scalar fallback and with every instruction set the
  # benchmarks dispatch to that this machine can run.
  if(TARGET balcal_catch_main)
    set(balcal_cpuinfo "")
    if(EXISTS /proc/cpuinfo)
      file(READ /proc/cpuinfo balcal_cpuinfo)
    endif()
    function(balcal_add_batch_test suffix)
      cmake_parse_arguments(ARG "" "" "OPTIONS;DEFINITIONS" ${ARGN})
      add_executable(test_batch_${suffix} ${PROJECT_SOURCE_DIR}/tests/test_batch.cpp)
      target_link_libraries(test_batch_${suffix} PRIVATE balcal::balcal balcal_core_instances
        balcal_catch_main balcal_warnings)
      target_include_directories(test_batch_${suffix} SYSTEM PRIVATE ${balcal_xsimd_includes})
      target_compile_options(test_batch_${suffix} PRIVATE ${ARG_OPTIONS})
      target_compile_definitions(test_batch_${suffix} PRIVATE ${ARG_DEFINITIONS})
      add_test(NAME test_batch_${suffix} COMMAND test_batch_${suffix})
      balcal_release_check(test_batch_${suffix} test_batch_${suffix})
    endfunction()
    balcal_add_batch_test(scalar DEFINITIONS BALCAL_BATCH_SIMD=0)
    if(balcal_isa_kernels)
      if(balcal_cpuinfo MATCHES "[ \t]avx2[ \t\n]" AND balcal_cpuinfo MATCHES "[ \t]fma[ \t\n]")
        balcal_add_batch_test(avx2 OPTIONS ${balcal_flags_avx2})
      endif()
      if(balcal_cpuinfo MATCHES "[ \t]avx512bw[ \t\n]" AND balcal_cpuinfo MATCHES "[ \t]avx512vl[ \t\n]"
         AND balcal_cpuinfo MATCHES "[ \t]avx512dq[ \t\n]")
        # GCC 12 reports false -Warray-bounds in Eigen's AVX-512 packet loads of small matrices.
        balcal_add_batch_test(avx512 OPTIONS ${balcal_flags_avx512} -Wno-uninitialized -Wno-maybe-uninitialized
                              -Wno-array-bounds -Wno-stringop-overflow)
      endif()
    endif()
  endif()
endif()
