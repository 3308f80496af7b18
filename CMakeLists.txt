cmake_minimum_required(VERSION 3.25)
project(balcal VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Near-vertical accelerometer attitude correction for drilling tools")

option(BALCAL_BUILD_TESTS "Build the balcal tests" ${PROJECT_IS_TOP_LEVEL})
option(BALCAL_BUILD_APPS "Build the balcal command-line app" ${PROJECT_IS_TOP_LEVEL})
option(BALCAL_BUILD_BENCHMARKS "Build the balcal benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(BALCAL_BUILD_FUZZERS "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)  # before the target: its INSTALL_INTERFACE uses CMAKE_INSTALL_INCLUDEDIR

# --- The header-only core --------------------------------------------------------------------
add_library(balcal INTERFACE)
add_library(balcal::balcal ALIAS balcal)
target_include_directories(balcal INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(balcal INTERFACE cxx_std_20)
target_link_libraries(balcal INTERFACE Eigen3::Eigen)

# Strict warnings for the project's own targets only (never exported).
add_library(balcal_warnings INTERFACE)
target_compile_options(balcal_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

# --- Install and package ---------------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/balcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS balcal EXPORT balcalTargets)
install(EXPORT balcalTargets NAMESPACE balcal:: DESTINATION ${CMAKE_INSTALL_DATADIR}/balcal/cmake)
configure_package_config_file(cmake/balcalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/balcalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/balcal/cmake)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/balcalConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/balcalConfig.cmake ${PROJECT_BINARY_DIR}/balcalConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_DATADIR}/balcal/cmake)

# --- Project targets -------------------------------------------------------------------------
# The core's heaviest templates (calibrate, linearize_design; float and double) compiled once
# for the project's own targets, which see them as extern templates: it cuts the build time of
# the tests and the app by more than half. Not installed, not exported.
if(BALCAL_BUILD_APPS OR BALCAL_BUILD_TESTS OR BALCAL_BUILD_BENCHMARKS)
  add_library(balcal_core_instances STATIC src/instances/core_instances.cpp)
  target_link_libraries(balcal_core_instances PUBLIC balcal::balcal PRIVATE balcal_warnings)
  target_compile_definitions(balcal_core_instances INTERFACE BALCAL_EXTERN_TEMPLATES)
endif()
# The Release half of scripts/test (docs/reliability.md, "What runs where"): the whole suite runs
# under the asan preset; the Release build adds the checks a sanitizer build masks or cannot make
# (heap counting, -fno-exceptions builds, per-instruction-set kernels, the benchmarks, Release
# memory bounds). `balcal_release_check(test target)` labels a test `release` and makes
# `balcal_release_checks` build its target; scripts/test runs `ctest -L release`.
add_custom_target(balcal_release_checks)
function(balcal_release_check test target)
  set_tests_properties(${test} PROPERTIES LABELS release)
  add_dependencies(balcal_release_checks ${target})
endfunction()

# Precompiled headers for the targets whose objects all parse the same heavy headers (the tests:
# Catch2, Eigen; the app: CLI11), so that a build without a compiler cache (CI) parses them once.
# Off when ccache is the compiler launcher: with a warm cache every object is a hit anyway, and
# ccache does not cache a compile that uses a precompiled header unless told to be sloppy about it.
set(balcal_launcher "${CMAKE_CXX_COMPILER_LAUNCHER}")
if(NOT balcal_launcher)
  set(balcal_launcher "$ENV{CMAKE_CXX_COMPILER_LAUNCHER}")
endif()
set(balcal_pch_default ON)
if(balcal_launcher MATCHES "ccache")
  set(balcal_pch_default OFF)
endif()
option(BALCAL_PCH "Precompile the headers the tests and the app share (off under ccache)"
       ${balcal_pch_default})

# The instruction sets the batch kernels are compiled for (app, benchmarks, per-ISA tests): set
# here, once, so that every subdirectory sees the same variables.
include(BalcalIsa)

if(BALCAL_BUILD_APPS OR BALCAL_BUILD_TESTS OR BALCAL_BUILD_BENCHMARKS)
  add_subdirectory(src)
endif()
if(BALCAL_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(BALCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BALCAL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(BALCAL_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
