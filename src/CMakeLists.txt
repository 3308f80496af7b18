# Non-template code the app needs: CSV, data sets, evaluation, reports, plots, simulator.
file(GLOB balcal_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(balcal_app_sources)
  find_package(fmt REQUIRED)
  find_package(Threads REQUIRED)

  # The batch solver once per instruction set, chosen at run time (batch_solver.hpp). Listed
  # after the glob's batch_solver.cpp: in the archive the baseline object comes first.
  set(balcal_isa_dir ${CMAKE_CURRENT_SOURCE_DIR}/batch_isa)
  set(balcal_isa_sources ${balcal_isa_dir}/solver_scalar.cpp)
  # The session kernels (session_kernels.hpp) repeat the scalar simulator's roundings lane by
  # lane: no multiply-add may be fused in them, nor in the simulator itself (whatever
  # CMAKE_CXX_FLAGS enables).
  set(balcal_no_contract -ffp-contract=off)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/simulate.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/session_kernels.cpp PROPERTIES COMPILE_OPTIONS "${balcal_no_contract}")
  set(balcal_isa_defs "")
  if(balcal_isa_kernels OR balcal_baseline_simd)
    # The baseline SIMD set: SSE2 on x86-64, e.g. NEON elsewhere.
    list(APPEND balcal_isa_sources ${balcal_isa_dir}/solver_sse2.cpp ${balcal_isa_dir}/session_sse2.cpp)
    list(APPEND balcal_isa_defs BALCAL_APP_HAVE_BASELINE_SIMD)
    if(balcal_isa_kernels)
      # Pinned to the x86-64 baseline whatever CMAKE_CXX_FLAGS asks (-march=native, -mavx2, ...):
      # "sse2" promises the same bits on every x86-64 CPU.
      set_source_files_properties(${balcal_isa_dir}/solver_sse2.cpp PROPERTIES COMPILE_OPTIONS
        "${balcal_flags_baseline}")
      set_source_files_properties(${balcal_isa_dir}/session_sse2.cpp PROPERTIES COMPILE_OPTIONS
        "${balcal_flags_baseline};${balcal_no_contract}")
    else()
      set_source_files_properties(${balcal_isa_dir}/session_sse2.cpp PROPERTIES COMPILE_OPTIONS
        "${balcal_no_contract}")
    endif()
  endif()
  if(balcal_isa_kernels)
    list(APPEND balcal_isa_sources ${balcal_isa_dir}/solver_avx2.cpp ${balcal_isa_dir}/solver_avx512.cpp
      ${balcal_isa_dir}/session_avx2.cpp ${balcal_isa_dir}/session_avx512.cpp)
    list(APPEND balcal_isa_defs BALCAL_APP_HAVE_AVX2 BALCAL_APP_HAVE_AVX512)
    # -O3 (as Release) whatever the build type: at -O0/-Og the compiler leaves small inline
    # functions out of line in these objects, each one more copy the linker could keep for the
    # whole program (batch_solver.hpp); at -O3 they are inlined. Never instrumented by the
    # sanitizers: under ASan at -O3 these two objects took 230 and 160 s to compile (half the
    # CI run), and the same kernel source runs under ASan in test_batch (docs/reliability.md).
    set(balcal_isa_common -O3 -fno-sanitize=all)
    set_source_files_properties(${balcal_isa_dir}/solver_avx2.cpp PROPERTIES COMPILE_OPTIONS
      "${balcal_flags_avx2};${balcal_isa_common}")
    # GCC 12 reports false -Warray-bounds in Eigen's AVX-512 packet code of small matrices, and
    # (under the sanitizers) -Wuninitialized inside its own avx512fintrin.h.
    set(balcal_avx512_quiet -Wno-uninitialized -Wno-array-bounds)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      list(APPEND balcal_avx512_quiet -Wno-maybe-uninitialized -Wno-stringop-overflow)
    endif()
    set_source_files_properties(${balcal_isa_dir}/solver_avx512.cpp PROPERTIES COMPILE_OPTIONS
      "${balcal_flags_avx512};${balcal_isa_common};${balcal_avx512_quiet}")
    set_source_files_properties(${balcal_isa_dir}/session_avx2.cpp PROPERTIES COMPILE_OPTIONS
      "${balcal_flags_avx2};${balcal_isa_common};${balcal_no_contract}")
    set_source_files_properties(${balcal_isa_dir}/session_avx512.cpp PROPERTIES COMPILE_OPTIONS
      "${balcal_flags_avx512};${balcal_isa_common};${balcal_avx512_quiet};${balcal_no_contract}")
  endif()
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/batch_solver.cpp PROPERTIES
    COMPILE_DEFINITIONS "${balcal_isa_defs}")

  add_library(balcal_app STATIC ${balcal_app_sources} ${balcal_isa_sources})
  target_include_directories(balcal_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(balcal_app SYSTEM PUBLIC ${balcal_xsimd_includes})
  target_link_libraries(balcal_app PUBLIC balcal::balcal balcal_core_instances fmt::fmt Threads::Threads
    PRIVATE balcal_warnings)
endif()
