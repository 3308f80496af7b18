find_package(Catch2 2.13 REQUIRED)

# One Catch2 executable per test source; each registered with ctest under its own name.
add_library(balcal_catch_main STATIC catch_main.cpp)
target_link_libraries(balcal_catch_main PUBLIC Catch2::Catch2)
# The runner (Catch2's main, reporters, assertion handling) is not what the tests check: it is
# compiled without optimisation (38 s of compile CPU at -O3, 18 s at -O0), and in a sanitizer
# build without instrumentation. The noexcept runner below as well.
set(balcal_catch_main_options -O0)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  list(APPEND balcal_catch_main_options -fno-sanitize=all)
endif()
target_compile_options(balcal_catch_main PRIVATE ${balcal_catch_main_options})

# The headers every test parses (Catch2, the core with Eigen, fmt, the standard library: about
# 5 s of each test object's compile time, most of it for the light tests) precompiled once and
# shared by the test executables (BALCAL_PCH, the top CMakeLists.txt). A test source that
# defines a macro before its first #include (EIGEN_RUNTIME_NO_MALLOC, eigen_assert) is compiled
# without them: the precompiled headers come first.
set(balcal_test_pch_libs balcal::balcal balcal_core_instances balcal_catch_main balcal_warnings)
if(TARGET balcal_app)
  list(APPEND balcal_test_pch_libs balcal_app)
endif()
if(BALCAL_PCH)
  set(balcal_pch_source ${CMAKE_CURRENT_BINARY_DIR}/balcal_test_pch.cpp)
  file(CONFIGURE OUTPUT ${balcal_pch_source} CONTENT "// The owner of the tests' precompiled headers.\n")
  add_library(balcal_test_pch OBJECT ${balcal_pch_source})
  target_link_libraries(balcal_test_pch PRIVATE ${balcal_test_pch_libs})
  target_compile_definitions(balcal_test_pch PRIVATE BALCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_precompile_headers(balcal_test_pch PRIVATE <catch2/catch.hpp> [["balcal/balcal.hpp"]]
    <fmt/format.h> <algorithm> <array> <cmath> <filesystem> <fstream> <limits> <random> <sstream>
    <string> <vector>)
endif()

function(balcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
  if(NOT ARG_SOURCES)
    set(ARG_SOURCES ${name}.cpp)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE balcal::balcal balcal_core_instances balcal_catch_main
    balcal_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS}
    BALCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  list(GET ARG_SOURCES 0 src)
  file(READ ${src} text)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
  if(TARGET balcal_test_pch AND ARG_LIBS STREQUAL "balcal_app" AND NOT ARG_DEFINITIONS)
    string(FIND "${text}" "\n#include" first_include)
    string(SUBSTRING "${text}" 0 ${first_include} head)
    if(NOT head MATCHES "(^|\n)#define")
      target_precompile_headers(${name} REUSE_FROM balcal_test_pch)
    endif()
  endif()
  # Test cases tagged [heavy] (large Monte Carlo runs, dense sweeps: numbers, not memory
  # handling) are left out under the sanitizers, where they take minutes; the test joins the
  # Release half of scripts/test instead, which runs it whole.
  set(filter "")
  if(text MATCHES "\\[heavy\\]")
    if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
      set(filter "~[heavy]")
    else()
      set(balcal_heavy_tests ${balcal_heavy_tests} ${name} PARENT_SCOPE)
    endif()
  endif()
  add_test(NAME ${name} COMMAND ${name} ${filter})
endfunction()

# Every tests/test_*.cpp is one test executable; all link the app library when it exists, so a
# new test needs no edit here.
file(GLOB balcal_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS balcal_test_sources)
  get_filename_component(name ${src} NAME_WE)
  if(TARGET balcal_app)
    balcal_add_test(${name} SOURCES ${src} LIBS balcal_app)
  else()
    balcal_add_test(${name} SOURCES ${src})
  endif()
endforeach()

# In the Release half of scripts/test as well: operator new is counted only without ASan, the
# 10⁶-row file's memory bound is the Release one, the golden outputs are checked on the
# Release app users run, and the session kernels' bits against the optimised scalar code.
# (test_no_malloc's Release run is its -fno-exceptions build below, where that is built.)
option(BALCAL_BUILD_NOEXCEPT_TESTS "Build test_no_malloc again with -fno-exceptions" ON)
set(balcal_release_copies test_batch test_large_input test_cli test_session_kernels
    ${balcal_heavy_tests})
if(NOT BALCAL_BUILD_NOEXCEPT_TESTS)
  list(APPEND balcal_release_copies test_no_malloc)
endif()
foreach(t IN LISTS balcal_release_copies)
  if(TARGET ${t})
    balcal_release_check(${t} ${t})
  endif()
endforeach()

# CLI tests run the balcal executable.
foreach(t IN ITEMS test_cli test_bad_input test_large_input test_apply test_outputs test_plausibility
        test_calibration_file test_temperature_calibration)
  if(TARGET ${t} AND TARGET balcal_cli)
    target_compile_definitions(${t} PRIVATE BALCAL_CLI="$<TARGET_FILE:balcal_cli>")
    add_dependencies(${t} balcal_cli)
  endif()
endforeach()

# The firmware headers of `balcal calibrate --format cpp|c` are compiled by the test itself.
find_program(BALCAL_C_COMPILER NAMES cc gcc clang)
if(TARGET test_calibration_file AND BALCAL_C_COMPILER)
  target_compile_definitions(test_calibration_file PRIVATE BALCAL_CXX="${CMAKE_CXX_COMPILER}"
    BALCAL_CC="${BALCAL_C_COMPILER}")
endif()

# The run-time kernel choice keeps baseline copies of the inline functions its wider-ISA objects
# share with the rest of the program (docs/batch.md, "One-definition rule";
# tests/cmake/check_isa_symbols.cmake).
if(TARGET balcal_app AND CMAKE_NM)
  add_test(NAME batch_solver_symbols
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} "-DOBJECTS=$<TARGET_OBJECTS:balcal_app>"
                   -DISA_SETS=${balcal_isa_symbols_file}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_isa_symbols.cmake)
endif()

# One binary for every CPU: the app on emulated CPUs without AVX-512 and without AVX
# (qemu-user, installed by scripts/bootstrap; tests/cmake/check_cpu_emulation.cmake), compared
# with the native run of the same set, so the host needs AVX2 and FMA. Not in a sanitizer build:
# ASan's shadow memory does not run under qemu-user.
find_program(BALCAL_QEMU_X86_64 qemu-x86_64)
set(balcal_host_cpuinfo "")
if(EXISTS /proc/cpuinfo)
  file(READ /proc/cpuinfo balcal_host_cpuinfo)
endif()
if(TARGET balcal_cli AND BALCAL_QEMU_X86_64 AND balcal_isa_kernels
   AND balcal_host_cpuinfo MATCHES "[ \t]avx2[ \t\n]" AND balcal_host_cpuinfo MATCHES "[ \t]fma[ \t\n]"
   AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_test(NAME cpu_emulation
           COMMAND ${CMAKE_COMMAND} -DQEMU=${BALCAL_QEMU_X86_64} -DBALCAL=$<TARGET_FILE:balcal_cli>
                   -DSAMPLE=${PROJECT_SOURCE_DIR}/data/sample_turntable.csv
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cpu_emulation
                   -DISA_SETS=${balcal_isa_symbols_file}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_cpu_emulation.cmake)
  balcal_release_check(cpu_emulation balcal_cli)
endif()

# The installed package and the README's example are checked in the Release half of scripts/test
# only: what they check (packaging, that the example compiles and runs) is the same under the
# sanitizers, which would only make them slower.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  # The installed package works for a consumer project (find_package(balcal 0.1)).
  add_test(NAME install_consumer
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.cmake)
  # cmake --install installs the app as well.
  if(TARGET balcal_cli)
    balcal_release_check(install_consumer balcal_cli)
  else()
    set_tests_properties(install_consumer PROPERTIES LABELS release)
  endif()

  # The README's C++ example compiles and runs: its first ```cpp block, extracted at configure
  # time.
  file(READ ${PROJECT_SOURCE_DIR}/README.md balcal_readme)
  string(REGEX MATCH "```cpp\n([^`]*)```" balcal_readme_block "${balcal_readme}")
  if(NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "README.md has no ```cpp example block")
  endif()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/readme_example.cpp "${CMAKE_MATCH_1}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
  # It links the core's instances (the code is the same; calibrate() is not compiled again).
  add_executable(readme_example ${CMAKE_CURRENT_BINARY_DIR}/readme_example.cpp)
  target_link_libraries(readme_example PRIVATE balcal::balcal balcal_core_instances balcal_warnings)
  add_test(NAME readme_example COMMAND readme_example)
  balcal_release_check(readme_example readme_example)
endif()

# No include in src/ runs from a lower room to a higher one (src/README.md).
add_test(NAME room_order COMMAND ${PROJECT_SOURCE_DIR}/scripts/room-order)

# The format check: every tracked C++ source formatted as .clang-format says (clang-format 14;
# skipped with a message where it is missing). scripts/format fixes drift.
add_test(NAME format_check
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/format/check_format.cmake)
set_tests_properties(format_check PROPERTIES SKIP_REGULAR_EXPRESSION "format check skipped")

# The longest tests start first (ctest runs in decreasing COST before it has timings of its own,
# as in a fresh clone), so that none of them holds up the end of a parallel run: test_batch
# under ASan, install_consumer (a whole consumer build) in Release.
foreach(t IN ITEMS test_batch install_consumer)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES COST 100)
  endif()
endforeach()

# The core without exceptions: test_no_malloc (every core entry point, its failure paths, float
# and double, Eigen's heap switched off around each call, operator new counted) compiled again
# with -fno-exceptions and Catch2's CATCH_CONFIG_DISABLE_EXCEPTIONS, linking only the core
# (BALCAL_NOEXCEPT_BUILD defined). It is also the Release run of test_no_malloc. The other core
# tests are not built a second time: what a -fno-exceptions build checks is that the headers
# compile and the same calls run without exceptions, which this test and the Cortex-M4F build
# below (-fno-exceptions, docs/firmware.md) check for every header. Off in the asan preset (the
# same test runs there with exceptions).
if(BALCAL_BUILD_NOEXCEPT_TESTS)
  add_library(balcal_catch_main_noexcept STATIC catch_main.cpp)
  target_link_libraries(balcal_catch_main_noexcept PUBLIC Catch2::Catch2)
  target_compile_definitions(balcal_catch_main_noexcept PUBLIC CATCH_CONFIG_DISABLE_EXCEPTIONS)
  target_compile_options(balcal_catch_main_noexcept PUBLIC -fno-exceptions
    PRIVATE ${balcal_catch_main_options})
  # The core's extern templates, compiled without exceptions too (see the top CMakeLists.txt).
  add_library(balcal_core_instances_noexcept STATIC ${PROJECT_SOURCE_DIR}/src/instances/core_instances.cpp)
  target_link_libraries(balcal_core_instances_noexcept PUBLIC balcal::balcal PRIVATE balcal_warnings)
  target_compile_options(balcal_core_instances_noexcept PUBLIC -fno-exceptions)
  target_compile_definitions(balcal_core_instances_noexcept INTERFACE BALCAL_EXTERN_TEMPLATES)
  add_executable(test_no_malloc_noexcept test_no_malloc.cpp)
  target_include_directories(test_no_malloc_noexcept PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_no_malloc_noexcept PRIVATE balcal::balcal
    balcal_core_instances_noexcept balcal_catch_main_noexcept balcal_warnings)
  target_compile_definitions(test_no_malloc_noexcept PRIVATE
    BALCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" BALCAL_NOEXCEPT_BUILD)
  add_test(NAME test_no_malloc_noexcept COMMAND test_no_malloc_noexcept)
  balcal_release_check(test_no_malloc_noexcept test_no_malloc_noexcept)
endif()

# The core built for a Cortex-M4F and run under QEMU (tests/target/firmware_tests.cmake,
# docs/firmware.md).
include(target/firmware_tests.cmake)
