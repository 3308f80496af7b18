# The Cortex-M4F firmware build (docs/firmware.md): a project of its own, configured with the
# cross toolchain by tests/target/run_firmware_test.cmake (ctest firmware_*) and by
# scripts/firmware-size:
#
#   cmake -S tests/target -B DIR -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake
#         -DBALCAL_TARGET_CASES_DIR=<dir of firmware_cases_data.hpp> [-DBALCAL_TARGET_OPT=-Os]
#         -DBALCAL_TARGET_GENERATED_CPP=<header of calibrate --format cpp --scalar float>
#         -DBALCAL_TARGET_GENERATED_C=<header of calibrate --format c --scalar float>
#         -DBALCAL_TARGET_GENERATED_TEMPERATURE_CPP=<the same over temperature, --name
#                                                  balcal_cal_temperature>
#         -DBALCAL_TARGET_GENERATED_TEMPERATURE_C=<the same, --format c>
#
# Targets: firmware_test.elf (the QEMU test program, target_main.cpp, with the four generated
# headers), the negative controls firmware_negative_{double,heap,exceptions}.elf (which the image
# check must reject), and, with `--target firmware_sizes`, one image per entry point plus a
# baseline.
cmake_minimum_required(VERSION 3.25)
project(balcal_firmware LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU" OR NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "arm"
   OR NOT BALCAL_ARM_CXX_FLAGS)
  message(FATAL_ERROR "tests/target is the Cortex-M4F build: configure it with "
                      "-DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake")
endif()
set(BALCAL_TARGET_CASES_DIR "" CACHE PATH "Directory of firmware_cases_data.hpp (firmware_host_cases data)")
if(NOT EXISTS "${BALCAL_TARGET_CASES_DIR}/firmware_cases_data.hpp")
  message(FATAL_ERROR "BALCAL_TARGET_CASES_DIR must hold firmware_cases_data.hpp "
                      "(written by `firmware_host_cases data FILE`)")
endif()
set(BALCAL_TARGET_OPT "-O2" CACHE STRING "Optimisation of the firmware build: -Os or -O2")
set(BALCAL_TARGET_GENERATED_CPP "" CACHE FILEPATH
    "Header written by balcal calibrate --format cpp --scalar float")
set(BALCAL_TARGET_GENERATED_C "" CACHE FILEPATH
    "Header written by balcal calibrate --format c --scalar float")
set(BALCAL_TARGET_GENERATED_TEMPERATURE_CPP "" CACHE FILEPATH
    "Header over temperature: calibrate --format cpp --scalar float --name balcal_cal_temperature")
set(BALCAL_TARGET_GENERATED_TEMPERATURE_C "" CACHE FILEPATH
    "Header over temperature: calibrate --format c --scalar float --name balcal_cal_temperature")
foreach(format CPP C TEMPERATURE_CPP TEMPERATURE_C)
  if(NOT EXISTS "${BALCAL_TARGET_GENERATED_${format}}")
    message(FATAL_ERROR "BALCAL_TARGET_GENERATED_${format} must name the header of "
                        "`balcal calibrate --format <cpp|c> --scalar float` (over temperature: "
                        "of data of several temperatures, --name balcal_cal_temperature)")
  endif()
endforeach()
# Eigen as Debian ships it, header-only, used as-is. EIGEN_NO_IO leaves out Eigen's stream
# output (<iostream> machinery the firmware never calls); EIGEN_DONT_VECTORIZE states that Eigen
# has no M-profile SIMD (the test image is 12 B smaller with it, docs/firmware.md);
# EIGEN_NO_MALLOC turns any heap allocation by Eigen into an assertion in a build with asserts
# (this one has NDEBUG: the image check is the guard).
# BALCAL_FLOAT_ONLY: balcal's float computes in float alone (the condition number that
# correction_from_matrices checks: the float SVD instead of the double closed form).
set(BALCAL_TARGET_EIGEN_DEFINITIONS "EIGEN_NO_IO;EIGEN_DONT_VECTORIZE;EIGEN_NO_MALLOC" CACHE STRING
    "Eigen settings of the firmware build")
set(balcal_target_definitions NDEBUG BALCAL_FLOAT_ONLY ${BALCAL_TARGET_EIGEN_DEFINITIONS}
    "BALCAL_TARGET_GENERATED_CPP=\"${BALCAL_TARGET_GENERATED_CPP}\""
    "BALCAL_TARGET_GENERATED_C=\"${BALCAL_TARGET_GENERATED_C}\""
    "BALCAL_TARGET_GENERATED_TEMPERATURE_CPP=\"${BALCAL_TARGET_GENERATED_TEMPERATURE_CPP}\""
    "BALCAL_TARGET_GENERATED_TEMPERATURE_C=\"${BALCAL_TARGET_GENERATED_TEMPERATURE_C}\"")
find_path(BALCAL_EIGEN_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH
          REQUIRED)

get_filename_component(balcal_root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXECUTABLE_SUFFIX .elf)

# Every firmware object: the scalar is float and no double may be promoted; -ffp-contract=off so
# that C·M rounds as on the host (bit-identical; the host has no FMA in its baseline), which
# fused multiply-adds (VFMA) would not give.
# (Measured: with -ffp-contract=fast the test image is 468 B smaller and most corrected vectors
# differ from the host's in the last bit.) The CPU flags come from the toolchain's list, whatever
# CMAKE_CXX_FLAGS says.
set(balcal_target_flags ${BALCAL_ARM_CPU_FLAGS} ${BALCAL_TARGET_OPT} -Wall -Wextra -Wpedantic
    -Werror -Wdouble-promotion -ffunction-sections -fdata-sections -fstack-usage -ffp-contract=off)
list(REMOVE_ITEM BALCAL_ARM_CXX_FLAGS ${BALCAL_ARM_CPU_FLAGS})  # -fno-exceptions -fno-rtti
set(balcal_target_cxx_flags ${BALCAL_ARM_CXX_FLAGS})
# newlib-nano (--specs=nano.specs): its reentrancy structure, which libm's errno brings, is
# 136 B of RAM instead of full newlib's 1104 B (measured on the attitude image); nothing else of
# the C library is linked.
set(balcal_target_link_flags ${BALCAL_ARM_CPU_FLAGS} -nostartfiles --specs=nano.specs
    -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld -Wl,--gc-sections)

# The -Wdouble-promotion check itself must fire: a stray double promotion must fail the build.
try_compile(balcal_promotion_compiles ${CMAKE_CURRENT_BINARY_DIR}/negative_promotion
            SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/negative_promotion.cpp
            COMPILE_DEFINITIONS ${balcal_target_flags} ${balcal_target_cxx_flags}
            OUTPUT_VARIABLE balcal_promotion_output)
if(balcal_promotion_compiles)
  message(FATAL_ERROR "negative control: negative_promotion.cpp compiled with -Wdouble-promotion "
                      "-Werror; the firmware build would not catch a promoted double")
endif()
if(NOT balcal_promotion_output MATCHES "Wdouble-promotion")
  message(FATAL_ERROR "negative control: negative_promotion.cpp failed, but not on "
                      "-Wdouble-promotion:\n${balcal_promotion_output}")
endif()
message(STATUS "negative control: an implicit double promotion fails the build (-Wdouble-promotion)")

function(balcal_firmware_image name)
  cmake_parse_arguments(ARG "EXCLUDE_FROM_ALL" "" "SOURCES;DEFINITIONS;OPTIONS;LINK_OPTIONS" ${ARGN})
  if(ARG_EXCLUDE_FROM_ALL)
    add_executable(${name} EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp ${ARG_SOURCES})
  else()
    add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp ${ARG_SOURCES})
  endif()
  target_include_directories(${name} PRIVATE ${balcal_root}/include ${CMAKE_CURRENT_SOURCE_DIR}
                             ${BALCAL_TARGET_CASES_DIR})
  target_include_directories(${name} SYSTEM PRIVATE ${BALCAL_EIGEN_INCLUDE_DIR})
  target_compile_definitions(${name} PRIVATE ${balcal_target_definitions} ${ARG_DEFINITIONS})
  target_compile_options(${name} PRIVATE ${balcal_target_flags}
                         $<$<COMPILE_LANGUAGE:CXX>:${balcal_target_cxx_flags}> ${ARG_OPTIONS})
  target_link_options(${name} PRIVATE ${balcal_target_link_flags} ${ARG_LINK_OPTIONS}
                      -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map)
endfunction()

# The QEMU test program, with the generated firmware headers over inclination (generated_cpp.cpp
# and generated_c.c, compiled as C99) and over temperature (generated_temperature_cpp.cpp and
# generated_temperature_c.c).
set(balcal_generated_sources ${CMAKE_CURRENT_SOURCE_DIR}/generated_cpp.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/generated_c.c ${CMAKE_CURRENT_SOURCE_DIR}/generated_temperature_cpp.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/generated_temperature_c.c)
balcal_firmware_image(firmware_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/target_main.cpp
                      ${balcal_generated_sources})

# Negative controls: the image check must reject these (tests/target/check_image.cmake).
balcal_firmware_image(firmware_negative_double
                      SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/negative_control.cpp
                      DEFINITIONS BALCAL_NEGATIVE_CONTROL_DOUBLE=1)
balcal_firmware_image(firmware_negative_heap
                      SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/negative_control.cpp
                      DEFINITIONS BALCAL_NEGATIVE_CONTROL_HEAP=1)
# With exceptions on (this image alone) and newlib's system-call stubs (libnosys), which a throw's
# abort path needs to link.
balcal_firmware_image(firmware_negative_exceptions
                      SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/negative_control.cpp
                      DEFINITIONS BALCAL_NEGATIVE_CONTROL_EXCEPTIONS=1 OPTIONS -fexceptions
                      LINK_OPTIONS --specs=nosys.specs)

# One image per entry point (the names of firmware_path.hpp's Entry, read from it), the
# rebuild of a correction from stored matrices, the generated headers' solve() and the baseline:
# scripts/firmware-size.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/firmware_path.hpp balcal_path_text)
string(REGEX MATCHALL "\n  X\\(([a-z_0-9]+)," balcal_entry_lines "${balcal_path_text}")
set(balcal_entries attitude)
foreach(line IN LISTS balcal_entry_lines)
  string(REGEX REPLACE "\n  X\\(([a-z_0-9]+)," "\\1" entry "${line}")
  list(APPEND balcal_entries ${entry})
endforeach()
add_custom_target(firmware_sizes)
set(balcal_size_images "baseline:" "correction_from_matrices:BALCAL_FIRMWARE_SIZE_REBUILD=1"
    "generated_cpp:BALCAL_FIRMWARE_SIZE_GENERATED_CPP=1"
    "generated_c:BALCAL_FIRMWARE_SIZE_GENERATED_C=1"
    "generated_temperature_cpp:BALCAL_FIRMWARE_SIZE_GENERATED_TEMPERATURE_CPP=1"
    "generated_temperature_c:BALCAL_FIRMWARE_SIZE_GENERATED_TEMPERATURE_C=1")
foreach(entry IN LISTS balcal_entries)
  list(APPEND balcal_size_images "${entry}:BALCAL_FIRMWARE_SIZE_ENTRY=${entry}")
endforeach()
foreach(image IN LISTS balcal_size_images)
  string(REPLACE ":" ";" image ${image})
  list(GET image 0 name)
  list(LENGTH image length)
  set(definition "")
  if(length GREATER 1)
    list(GET image 1 definition)
  endif()
  set(sources ${CMAKE_CURRENT_SOURCE_DIR}/size_main.cpp)
  if(name MATCHES "^generated_(.*_)?c$")  # that header's source alone
    list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/${name}.c)
  elseif(name MATCHES "^generated_")
    list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  endif()
  balcal_firmware_image(firmware_size_${name} EXCLUDE_FROM_ALL SOURCES ${sources}
                        DEFINITIONS ${definition})
  add_dependencies(firmware_sizes firmware_size_${name})
endforeach()
list(JOIN balcal_entries ";" balcal_entries_text)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/entries.txt "correction_from_matrices;${balcal_entries_text};generated_cpp;generated_c;generated_temperature_cpp;generated_temperature_c\n")
