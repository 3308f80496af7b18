# The Cortex-M4F firmware tests in the main build (included by tests/CMakeLists.txt;
# docs/firmware.md): the host side (firmware_host_cases) is built here, the cross build is a
# project of its own (tests/target/CMakeLists.txt) that the firmware_build test configures and
# builds with cmake/arm-none-eabi.cmake. In the Release checks (label release); not in a
# sanitizer build, where the same cross build would only run twice.
#
#   firmware_build    the cases, the cross build with the generated firmware headers (its
#                     configure fails if -Wdouble-promotion would let a promoted double through)
#   firmware_images   the image checks: no soft double, no heap, no exception tables; the
#                     negative controls must be caught
#   firmware_qemu     the test program on QEMU (MPS2 AN386, Cortex-M4), compared with the host
#
# They need arm-none-eabi-g++, newlib, its libstdc++ and qemu-system-arm (scripts/bootstrap);
# without them firmware_build fails and says what is missing.
if(NOT TARGET balcal_cli OR CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  return()
endif()

# The generated firmware headers the target and the host compile, written at build time:
# `balcal calibrate --format cpp|c --scalar float` of EABC-blend (a table of five sets, the sector
# choice and the blend) on the bundled sample, and the same over temperature (--name
# balcal_cal_temperature, so that both headers of a format share an image) on a turntable file
# simulated at 25, 85 and 150 °C (`balcal simulate --temperatures 25,85,150`, the default model
# and seed: a table of 3 temperatures × five sets; the grid of the library's temperature tables,
# host_cases.cpp, so that the same temperatures of the cases lie on, between and outside it).
# The C++ header interpolates linearly in temperature, the C header by the polynomial fit
# (--temperature-fit poly2, through the three temperatures): both appliers run on the target.
enable_language(C)
set(balcal_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/firmware_generated)
set(balcal_sample ${PROJECT_SOURCE_DIR}/data/sample_turntable.csv)
set(balcal_sample_temperatures ${balcal_generated_dir}/turntable_25_85_150_degC.csv)
add_custom_command(OUTPUT ${balcal_sample_temperatures}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${balcal_generated_dir}
                   COMMAND balcal_cli simulate --temperatures 25,85,150
                           -o ${balcal_sample_temperatures}
                   DEPENDS balcal_cli
                   COMMENT "balcal simulate --temperatures 25,85,150 (firmware test)")
set(balcal_generated_headers "")
set(balcal_temperature_fit_cpp linear)
set(balcal_temperature_fit_c poly2)
foreach(format IN ITEMS cpp c)
  set(header ${balcal_generated_dir}/calibration_${format}.h)
  set(temperature_header ${balcal_generated_dir}/calibration_temperature_${format}.h)
  add_custom_command(OUTPUT ${header}
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${balcal_generated_dir}
                     COMMAND balcal_cli calibrate ${balcal_sample} --method EABC-blend
                             --format ${format} --scalar float -o ${header}
                     DEPENDS balcal_cli ${balcal_sample}
                     COMMENT "balcal calibrate --format ${format} --scalar float (firmware test)")
  add_custom_command(OUTPUT ${temperature_header}
                     COMMAND balcal_cli calibrate ${balcal_sample_temperatures}
                             --method EABC-blend --format ${format} --scalar float
                             --temperature-fit ${balcal_temperature_fit_${format}}
                             --name balcal_cal_temperature -o ${temperature_header}
                     DEPENDS balcal_cli ${balcal_sample_temperatures}
                     COMMENT "balcal calibrate --format ${format} --scalar float, over temperature (firmware test)")
  list(APPEND balcal_generated_headers ${header} ${temperature_header})
endforeach()

add_executable(firmware_host_cases ${CMAKE_CURRENT_LIST_DIR}/host_cases.cpp
               ${CMAKE_CURRENT_LIST_DIR}/generated_cpp.cpp ${CMAKE_CURRENT_LIST_DIR}/generated_c.c
               ${CMAKE_CURRENT_LIST_DIR}/generated_temperature_cpp.cpp
               ${CMAKE_CURRENT_LIST_DIR}/generated_temperature_c.c ${balcal_generated_headers})
target_include_directories(firmware_host_cases PRIVATE ${CMAKE_CURRENT_LIST_DIR})
target_compile_definitions(firmware_host_cases PRIVATE
    BALCAL_TARGET_GENERATED_CPP="${balcal_generated_dir}/calibration_cpp.h"
    BALCAL_TARGET_GENERATED_C="${balcal_generated_dir}/calibration_c.h"
    BALCAL_TARGET_GENERATED_TEMPERATURE_CPP="${balcal_generated_dir}/calibration_temperature_cpp.h"
    BALCAL_TARGET_GENERATED_TEMPERATURE_C="${balcal_generated_dir}/calibration_temperature_c.h")
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/generated_c.c
                            ${CMAKE_CURRENT_LIST_DIR}/generated_temperature_c.c
                            PROPERTIES COMPILE_OPTIONS "-std=c99;-Wdouble-promotion")
target_link_libraries(firmware_host_cases PRIVATE balcal::balcal balcal_core_instances
                      balcal_warnings)

# The firmware build uses the main build's Eigen headers.
get_target_property(balcal_eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET balcal_eigen_include 0 balcal_eigen_include)
set(balcal_firmware_args -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DEIGEN_INCLUDE=${balcal_eigen_include}
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/firmware -DHOST_CASES=$<TARGET_FILE:firmware_host_cases>
    -DGENERATED_CPP=${balcal_generated_dir}/calibration_cpp.h
    -DGENERATED_C=${balcal_generated_dir}/calibration_c.h
    -DGENERATED_TEMPERATURE_CPP=${balcal_generated_dir}/calibration_temperature_cpp.h
    -DGENERATED_TEMPERATURE_C=${balcal_generated_dir}/calibration_temperature_c.h)
foreach(step IN ITEMS build images qemu)
  add_test(NAME firmware_${step}
           COMMAND ${CMAKE_COMMAND} -DSTEP=${step} ${balcal_firmware_args}
                   -P ${CMAKE_CURRENT_LIST_DIR}/run_firmware_test.cmake)
endforeach()
set_tests_properties(firmware_build PROPERTIES FIXTURES_SETUP balcal_firmware TIMEOUT 900)
set_tests_properties(firmware_images firmware_qemu PROPERTIES FIXTURES_REQUIRED balcal_firmware
                     TIMEOUT 300)
balcal_release_check(firmware_build firmware_host_cases)
balcal_release_check(firmware_images firmware_host_cases)
balcal_release_check(firmware_qemu balcal_cli)
