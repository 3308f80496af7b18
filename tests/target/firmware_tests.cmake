# The Cortex-M4F firmware tests in the main build (included by tests/CMakeLists.txt;
# docs/firmware.md): the host side (firmware_host_cases) is built here, the cross build is a
# project of its own (tests/target/CMakeLists.txt) that the firmware_build test configures and
# builds with cmake/arm-none-eabi.cmake. In the Release checks (label release); not in a
# sanitizer build, where the same cross build would only run twice.
#
#   firmware_build    cases and generated headers, the cross build (its configure fails if
#                     -Wdouble-promotion would let a promoted double through)
#   firmware_images   the image checks: no soft double, no heap, no exception tables; the
#                     negative controls must be caught
#   firmware_qemu     the test program on QEMU (MPS2 AN386, Cortex-M4), compared with the host
#
# They need arm-none-eabi-g++, newlib, its libstdc++ and qemu-system-arm (scripts/bootstrap);
# without them firmware_build fails and says what is missing.
if(NOT TARGET balcal_cli OR CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  return()
endif()

add_executable(firmware_host_cases ${CMAKE_CURRENT_LIST_DIR}/host_cases.cpp)
target_include_directories(firmware_host_cases PRIVATE ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(firmware_host_cases PRIVATE balcal::balcal balcal_core_instances
                      balcal_warnings)

# The firmware build uses the main build's Eigen headers.
get_target_property(balcal_eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET balcal_eigen_include 0 balcal_eigen_include)
set(balcal_firmware_args -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DEIGEN_INCLUDE=${balcal_eigen_include}
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/firmware -DHOST_CASES=$<TARGET_FILE:firmware_host_cases>
    -DBALCAL=$<TARGET_FILE:balcal_cli> -DSAMPLE=${PROJECT_SOURCE_DIR}/data/sample_turntable.csv)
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
