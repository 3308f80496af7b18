# The instruction sets the batch kernels are compiled for, once: their list (balcal_isa_set()
# below, widest first), their flags, and balcal_isa_units(), which generates one translation unit
# per set from a template for the app (src/isa/), the benchmarks (bench/) and the per-set tests.
# Only single source files get the flags: no exported target carries a target flag. Included
# once, by the top CMakeLists.txt (its variables are then visible in every subdirectory).
#
# Adding a set whose kernels include/balcal/batch.hpp already has (it names them from the
# compiler's macros: avx512, avx2, avx, sse4, sse2, neon, each _fma or _nofma) touches two files:
#   - here, one balcal_isa_set() line at its place in the widest-first order: KERNELS (the name
#     balcal::batch_isa() gives under its flags), CPUINFO (the /proc/cpuinfo flags of what its CPU
#     test checks; none for a set every CPU of the architecture runs), OWN_SYMBOLS (for a set with
#     CPUINFO: its batch namespace and xsimd's architecture type, as nm shows them) and FLAGS;
#   - src/isa/cpu_features.hpp, for a set with CPUINFO: its line {name, CPU test} in
#     isa_cpu_tests (and the test function, when no existing one checks exactly those features).
# Everything else follows from the list: the per-set units of the app (src/isa/solver.cpp.in,
# session.cpp.in) and of bench_solve (bench/memory_kernels.cpp.in), the dispatch tables, --isa's
# help and refusal, test_batch_<isa>, and the tests over the sets (test_batch_solver,
# test_session_kernels, batch_solver_symbols, cpu_emulation), which read isa_sets.hpp and
# isa_sets.cmake below.
#
#   balcal_isa_sets        the sets this build has, widest first (always ends with "scalar")
#   balcal_isa_kernels     ON when the per-set kernels are built (x86-64 and xsimd found)
#   balcal_baseline_simd   ON when xsimd is found on another architecture (a baseline SIMD set)
#   balcal_xsimd_includes  xsimd's include directories (empty when not found)
#   balcal_isa_header_dir  where isa_sets.hpp is generated (the list for C++: BALCAL_ISA_SETS)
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

# The flags must allow no more than src/isa/cpu_features.hpp checks at run time. GCC checks the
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
# x86-64-v3's features as /proc/cpuinfo names them (abm: LZCNT).
set(balcal_cpuinfo_v3 avx avx2 fma bmi1 bmi2 f16c movbe abm)

# Options of every unit of a set that not every CPU runs. -O3 (as Release) whatever the build
# type: at -O0/-Og the compiler leaves small inline functions out of line in these objects, each
# one more copy the linker could keep for the whole program (src/isa/batch_solver.hpp); at -O3
# they are inlined. Never instrumented by the sanitizers: under ASan at -O3 the AVX2 and AVX-512
# solver objects took 230 and 160 s to compile (half the CI run), and the same kernel source runs
# under ASan in test_batch (docs/reliability.md).
set(balcal_isa_wider_options -O3 -fno-sanitize=all)
# GCC 12 reports false -Warray-bounds in Eigen's AVX-512 packet code of small matrices, and
# (under the sanitizers) -Wuninitialized inside its own avx512fintrin.h.
set(balcal_avx512_quiet -Wno-uninitialized -Wno-array-bounds)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND balcal_avx512_quiet -Wno-maybe-uninitialized -Wno-stringop-overflow)
endif()

# balcal_isa_set(<name> KERNELS <balcal::batch_isa() it must give> [DEFAULT] [NO_SIMD]
#                [CPUINFO flags...] [OWN_SYMBOLS regex] [FLAGS options...])
#   DEFAULT      the set the project's own flags compile (the plain test_batch tests it)
#   NO_SIMD      the scalar fallback: no SIMD session-kernel unit; its session kernels are the
#                scalar simulator's (src/isa/session_dispatch.cpp)
#   CPUINFO      the /proc/cpuinfo flags of what its CPU test (src/isa/cpu_features.hpp) checks:
#                such a set is "wider" (not every CPU runs it; its units get
#                balcal_isa_wider_options), its test_batch_<name> is built only on a host that has
#                them, and the tests expect the CPU test to agree with them (test_batch_solver,
#                cpu_emulation)
#   OWN_SYMBOLS  inline symbols only this set's objects define (tests/cmake/check_isa_symbols.cmake)
set(balcal_isa_sets "")
macro(balcal_isa_set name)
  cmake_parse_arguments(balcal_isa_${name} "DEFAULT;NO_SIMD" "KERNELS;OWN_SYMBOLS" "CPUINFO;FLAGS" ${ARGN})
  list(APPEND balcal_isa_sets ${name})
endmacro()

if(balcal_isa_kernels)
  balcal_isa_set(avx512 KERNELS avx512_fma CPUINFO ${balcal_cpuinfo_v3} avx512f avx512cd avx512dq avx512bw avx512vl
                 OWN_SYMBOLS "batch_v1_avx512_fma|8avx512bwE" FLAGS ${balcal_flags_avx512} ${balcal_avx512_quiet})
  balcal_isa_set(avx2 KERNELS avx2_fma CPUINFO ${balcal_cpuinfo_v3} OWN_SYMBOLS "batch_v1_avx2_fma|4fma3INS_4avx2E"
                 FLAGS ${balcal_flags_avx2})
  # Pinned to the x86-64 baseline whatever CMAKE_CXX_FLAGS asks (-march=native, -mavx2, ...):
  # "sse2" has no FMA and promises the same bits on every x86-64 CPU.
  balcal_isa_set(sse2 KERNELS sse2_nofma DEFAULT FLAGS ${balcal_flags_baseline})
elseif(balcal_baseline_simd)
  balcal_isa_set(baseline DEFAULT)  # the architecture's baseline SIMD set, e.g. NEON
endif()
balcal_isa_set(scalar KERNELS scalar_nofma NO_SIMD FLAGS -DBALCAL_BATCH_SIMD=0)

# The list for C++ (src/isa/isa_dispatch.hpp): BALCAL_ISA_SETS(X) expands X(name) for each set.
set(balcal_isa_header_dir ${PROJECT_BINARY_DIR}/balcal_isa)
# BALCAL_ISA_SETS_BY_KIND(SIMD, NO_SIMD) the same, SIMD(name) for a set with SIMD session
# kernels, NO_SIMD(name) for the NO_SIMD one (src/isa/session_dispatch.cpp);
# BALCAL_ISA_SETS_CPUINFO(X) X(name, "its CPUINFO flags") (tests/test_batch_solver.cpp).
list(JOIN balcal_isa_sets ") X(" balcal_isa_x)
set(balcal_isa_by_kind "")
set(balcal_isa_cpuinfo "")
foreach(isa IN LISTS balcal_isa_sets)
  list(JOIN balcal_isa_${isa}_CPUINFO " " flags)
  string(APPEND balcal_isa_cpuinfo " X(${isa}, \"${flags}\")")
  if(balcal_isa_${isa}_NO_SIMD)
    string(APPEND balcal_isa_by_kind " NO_SIMD(${isa})")
  else()
    string(APPEND balcal_isa_by_kind " SIMD(${isa})")
  endif()
endforeach()
file(CONFIGURE OUTPUT ${balcal_isa_header_dir}/isa_sets.hpp CONTENT
     "#pragma once\n// Generated by cmake/BalcalIsa.cmake: the instruction sets of this build, widest first.\n#define BALCAL_ISA_SETS(X) X(${balcal_isa_x})\n#define BALCAL_ISA_SETS_BY_KIND(SIMD, NO_SIMD)${balcal_isa_by_kind}\n#define BALCAL_ISA_SETS_CPUINFO(X)${balcal_isa_cpuinfo}\n")
# The same for the CMake checks (tests/cmake/): every set (ALL_SETS), the wider ones
# (WIDER_SETS), each one's /proc/cpuinfo flags (CPUINFO_<isa>) and own symbols (OWN_SYMBOLS_<isa>).
set(balcal_isa_symbols_file ${balcal_isa_header_dir}/isa_sets.cmake)
set(balcal_isa_cmake_text "set(ALL_SETS ${balcal_isa_sets})\nset(WIDER_SETS \"\")\n")
foreach(isa IN LISTS balcal_isa_sets)
  string(APPEND balcal_isa_cmake_text "set(CPUINFO_${isa} ${balcal_isa_${isa}_CPUINFO})\n")
  if(balcal_isa_${isa}_CPUINFO)
    string(APPEND balcal_isa_cmake_text "list(APPEND WIDER_SETS ${isa})\n"
           "set(OWN_SYMBOLS_${isa} \"${balcal_isa_${isa}_OWN_SYMBOLS}\")\n")
  endif()
endforeach()
file(CONFIGURE OUTPUT ${balcal_isa_symbols_file} CONTENT "${balcal_isa_cmake_text}")

# The compile options of set `isa`'s units.
function(balcal_isa_options isa out)
  set(options ${balcal_isa_${isa}_FLAGS})
  if(balcal_isa_${isa}_CPUINFO)
    list(APPEND options ${balcal_isa_wider_options})
  endif()
  set(${out} "${options}" PARENT_SCOPE)
endfunction()

# True when this host's /proc/cpuinfo shows every flag set `isa` needs.
set(balcal_host_cpuinfo "")
if(EXISTS /proc/cpuinfo)
  file(READ /proc/cpuinfo balcal_host_cpuinfo)
endif()
function(balcal_isa_host_runs isa out)
  set(runs ON)
  foreach(flag IN LISTS balcal_isa_${isa}_CPUINFO)
    if(NOT balcal_host_cpuinfo MATCHES "[ \t]${flag}[ \t\n]")
      set(runs OFF)
    endif()
  endforeach()
  set(${out} ${runs} PARENT_SCOPE)
endfunction()

# balcal_isa_units(<out> TEMPLATE <file.cpp.in> PREFIX <name> [SIMD_ONLY] [OPTIONS options...])
# Generates ${CMAKE_CURRENT_BINARY_DIR}/<PREFIX>_<isa>.cpp for every set (SIMD_ONLY: not the
# NO_SIMD one) from TEMPLATE, where @BALCAL_ISA@ is the set's name, @BALCAL_ISA_KERNELS@ what
# balcal::batch_isa() must give there (empty: unchecked); sets the set's options plus OPTIONS on
# each and appends the files to <out>, widest first.
function(balcal_isa_units out)
  cmake_parse_arguments(ARG "SIMD_ONLY" "TEMPLATE;PREFIX" "OPTIONS" ${ARGN})
  set(files ${${out}})
  foreach(BALCAL_ISA IN LISTS balcal_isa_sets)
    if(ARG_SIMD_ONLY AND balcal_isa_${BALCAL_ISA}_NO_SIMD)
      continue()
    endif()
    set(BALCAL_ISA_KERNELS "${balcal_isa_${BALCAL_ISA}_KERNELS}")
    set(file ${CMAKE_CURRENT_BINARY_DIR}/${ARG_PREFIX}_${BALCAL_ISA}.cpp)
    configure_file(${ARG_TEMPLATE} ${file} @ONLY)
    balcal_isa_options(${BALCAL_ISA} options)
    set_source_files_properties(${file} PROPERTIES COMPILE_OPTIONS "${options};${ARG_OPTIONS}")
    list(APPEND files ${file})
  endforeach()
  set(${out} "${files}" PARENT_SCOPE)
endfunction()
