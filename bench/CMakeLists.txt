# Google Benchmark binaries, one per concept (issue 5); scripts/bench builds and runs them.
#
# No exported target gets a target flag: the per-instruction-set flags are set on single source
# files, and the binaries choose the widest kernels the CPU has at run time (the app's
# dispatcher, src/isa/isa_dispatch.hpp). bench_solve and bench_montecarlo use the app's library
# (balcal_app, bench/README.md).
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

function(balcal_add_benchmark name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE balcal::balcal balcal_core_instances benchmark::benchmark
    Threads::Threads balcal_warnings)
endfunction()

# bench_solve times the app's batch solver (balcal_app: src/isa/batch_solver.hpp, once per
# instruction set) against the memory-only kernels of the same set, compiled here once per set
# (memory_kernels.hpp; cmake/BalcalIsa.cmake), after memory_kernels.cpp (their run-time choice,
# baseline flags).
set(balcal_bench_memory_sources memory_kernels.cpp)
balcal_isa_units(balcal_bench_memory_sources TEMPLATE ${CMAKE_CURRENT_SOURCE_DIR}/memory_kernels.cpp.in
                 PREFIX memory_kernels)
balcal_add_benchmark(bench_solve ${balcal_bench_memory_sources})
target_include_directories(bench_solve PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_solve PRIVATE balcal_app)
balcal_add_benchmark(bench_calibrate)
balcal_add_benchmark(bench_stats)
# The Monte Carlo engine is app code (src/study/monte_carlo.hpp).
find_package(fmt REQUIRED)
balcal_add_benchmark(bench_montecarlo)
target_link_libraries(bench_montecarlo PRIVATE balcal_app fmt::fmt)

add_custom_target(balcal_benchmarks DEPENDS bench_solve bench_calibrate bench_stats bench_montecarlo)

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
  add_test(NAME bench_montecarlo_smoke COMMAND bench_montecarlo --benchmark_min_time=0 --trials=4)
  balcal_release_check(bench_montecarlo_smoke bench_montecarlo)

  # tests/test_batch.cpp again with the scalar fallback and with every instruction set the
  # benchmarks dispatch to that this machine can run.
  if(TARGET balcal_catch_main)
    function(balcal_add_batch_test suffix)
      cmake_parse_arguments(ARG "" "" "OPTIONS" ${ARGN})
      add_executable(test_batch_${suffix} ${PROJECT_SOURCE_DIR}/tests/test_batch.cpp)
      target_link_libraries(test_batch_${suffix} PRIVATE balcal::balcal balcal_core_instances
        balcal_catch_main balcal_warnings)
      target_include_directories(test_batch_${suffix} SYSTEM PRIVATE ${balcal_xsimd_includes})
      target_compile_options(test_batch_${suffix} PRIVATE ${ARG_OPTIONS})
      add_test(NAME test_batch_${suffix} COMMAND test_batch_${suffix})
      balcal_release_check(test_batch_${suffix} test_batch_${suffix})
    endfunction()
    # Every set but the one the project's own flags give (the plain test_batch), where this host
    # runs it.
    foreach(isa IN LISTS balcal_isa_sets)
      balcal_isa_host_runs(${isa} runs)
      if(runs AND NOT balcal_isa_${isa}_DEFAULT)
        balcal_isa_options(${isa} options)
        balcal_add_batch_test(${isa} OPTIONS ${options})
      endif()
    endforeach()
  endif()
endif()
