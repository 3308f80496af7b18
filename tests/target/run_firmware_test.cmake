# The Cortex-M4F firmware tests (docs/firmware.md), one step per ctest test:
#
#   cmake -DSTEP=build|images|qemu -DSOURCE_DIR=<repo> -DWORK=<dir> -DHOST_CASES=<firmware_host_cases>
#         -DGENERATED_CPP=<header> -DGENERATED_C=<header> -DGENERATED_TEMPERATURE_CPP=<header>
#         -DGENERATED_TEMPERATURE_C=<header> [-DOPT=-O2]
#         [-DEIGEN_INCLUDE=<dir of Eigen/Core>] -P run_firmware_test.cmake
#
#   build   the cases (firmware_host_cases data), then the cross build of tests/target/
#           (arm-none-eabi-g++, -Wdouble-promotion -Werror; its configure step proves that a
#           promoted double fails the build) with the generated firmware headers (`balcal
#           calibrate --format cpp|c --scalar float`, over inclination and over temperature,
#           written by the main build, firmware_tests.cmake), which firmware_host_cases has
#           compiled for the host
#   images  the image check (check_image.cmake) on the test program: no soft double, no heap,
#           no exception tables; and on the negative controls, which it must reject
#   qemu    the test program on QEMU's MPS2 AN386 (Cortex-M4), semihosting, with a timeout; its
#           output compared with the host's float results (firmware_host_cases compare)
foreach(var STEP SOURCE_DIR WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_firmware_test: ${var} not set")
  endif()
endforeach()
if(NOT DEFINED OPT)
  set(OPT -O2)
endif()

set(build_dir ${WORK}/build)

function(require_program var name)
  find_program(${var} ${name})
  if(NOT ${var})
    message(FATAL_ERROR "${name} not found: the firmware tests need Debian's gcc-arm-none-eabi, "
                        "libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib and "
                        "qemu-system-arm; scripts/bootstrap installs them")
  endif()
  set(${var} ${${var}} PARENT_SCOPE)
endfunction()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    list(JOIN ARGN " " text)
    message(FATAL_ERROR "${what} failed (${rc}): ${text}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

if(STEP STREQUAL "build")
  foreach(var HOST_CASES GENERATED_CPP GENERATED_C GENERATED_TEMPERATURE_CPP
              GENERATED_TEMPERATURE_C)
    if(NOT DEFINED ${var})
      message(FATAL_ERROR "run_firmware_test: ${var} not set")
    endif()
  endforeach()
  require_program(arm_gxx arm-none-eabi-g++)
  file(REMOVE_RECURSE ${WORK})
  file(MAKE_DIRECTORY ${WORK}/cases)
  run("the cases" ${HOST_CASES} data ${WORK}/cases/firmware_cases_data.hpp)
  set(eigen_args "")
  if(DEFINED EIGEN_INCLUDE)
    set(eigen_args -DBALCAL_EIGEN_INCLUDE_DIR=${EIGEN_INCLUDE})
  endif()
  run("configure of the firmware build" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/target
      -B ${build_dir} -G Ninja -DCMAKE_TOOLCHAIN_FILE=${SOURCE_DIR}/cmake/arm-none-eabi.cmake
      -DBALCAL_TARGET_CASES_DIR=${WORK}/cases -DBALCAL_TARGET_OPT=${OPT}
      -DBALCAL_TARGET_GENERATED_CPP=${GENERATED_CPP} -DBALCAL_TARGET_GENERATED_C=${GENERATED_C}
      -DBALCAL_TARGET_GENERATED_TEMPERATURE_CPP=${GENERATED_TEMPERATURE_CPP}
      -DBALCAL_TARGET_GENERATED_TEMPERATURE_C=${GENERATED_TEMPERATURE_C}
      ${eigen_args})
  message(STATUS "${run_output}")
  run("the firmware build" ${CMAKE_COMMAND} --build ${build_dir})
  message(STATUS "firmware build done: ${build_dir}")
elseif(STEP STREQUAL "images")
  require_program(arm_nm arm-none-eabi-nm)
  require_program(arm_readelf arm-none-eabi-readelf)
  foreach(check IN ITEMS "firmware_test:clean" "firmware_negative_double:double"
                         "firmware_negative_heap:heap" "firmware_negative_exceptions:exceptions")
    string(REPLACE ":" ";" check ${check})
    list(GET check 0 image)
    list(GET check 1 expect)
    run("the image check of ${image}" ${CMAKE_COMMAND} -DNM=${arm_nm} -DREADELF=${arm_readelf}
        -DIMAGE=${build_dir}/${image}.elf -DEXPECT=${expect} -P ${SOURCE_DIR}/tests/target/check_image.cmake)
    message(STATUS "${run_output}")
  endforeach()
elseif(STEP STREQUAL "qemu")
  require_program(qemu qemu-system-arm)
  if(NOT DEFINED HOST_CASES)
    message(FATAL_ERROR "run_firmware_test: HOST_CASES not set")
  endif()
  # Semihosting output arrives on QEMU's stderr; a hang (a fault loop, an endless wait) ends at
  # the timeout with a failure.
  execute_process(COMMAND ${qemu} -M mps2-an386 -cpu cortex-m4 -nographic -monitor none
                          -serial none -semihosting-config enable=on,target=native
                          -kernel ${build_dir}/firmware_test.elf
                  OUTPUT_VARIABLE out ERROR_FILE ${WORK}/target_output.txt RESULT_VARIABLE rc
                  TIMEOUT 120)
  file(READ ${WORK}/target_output.txt target_output)
  if(NOT rc EQUAL 0)
    string(SUBSTRING "${target_output}" 0 2000 head)
    message(FATAL_ERROR "the firmware test program failed under QEMU (${rc}):\n${out}\n${head}")
  endif()
  string(REGEX MATCHALL "STACK [a-z_0-9]+ [0-9]+" stacks "${target_output}")
  list(JOIN stacks "; " stacks)
  message(STATUS "deepest stack per entry point on the target, bytes: ${stacks}")
  run("the comparison with the host" ${HOST_CASES} compare ${WORK}/target_output.txt)
  message(STATUS "${run_output}")
  # Negative controls: the same output with one status changed must fail the comparison, for a
  # correction (entry 1, mean), the table (entry 5, table_blend), each temperature table (entries
  # 6 and 7, temperature_table_blend and _sector) and each generated header; and with the
  # temperature range (the third field from the end) of a temperature table and of each generated
  # header over temperature changed (case 0: the first reading at -20 degC, clamped below); and
  # with a generated header over temperature's corrected vector (Gx: 1.0f) and inclination
  # (100.0f) changed.
  foreach(control IN ITEMS "R 1 0 :status" "R 5 0 :status" "R 6 0 :status" "R 7 0 :status"
                           "R 6 0 :temperature range" "R 7 0 :temperature range"
                           "G cpp 0 :status" "G c 0 :status" "G temperature_cpp 0 :status"
                           "G temperature_c 0 :status" "G temperature_cpp 0 :temperature range"
                           "G temperature_c 0 :temperature range"
                           "G temperature_cpp 0 :corrected vector" "G temperature_c 0 :inclination")
    string(REPLACE ":" ";" control "${control}")
    list(GET control 0 prefix)
    list(GET control 1 field)
    string(FIND "${target_output}" "\n${prefix}" at)
    if(at LESS 0)
      message(FATAL_ERROR "negative control: the target's output has no line '${prefix}...'")
    endif()
    string(SUBSTRING "${target_output}" 0 ${at} before)
    math(EXPR at "${at} + 1")
    string(SUBSTRING "${target_output}" ${at} -1 rest)
    string(FIND "${rest}" "\n" eol)
    string(SUBSTRING "${rest}" 0 ${eol} line)
    string(SUBSTRING "${rest}" ${eol} -1 after)
    # The field's index in the line (firmware_cases.hpp), its wrong value and the comparison's
    # complaint.
    if(field STREQUAL "status")
      set(change 13 2 "different status")
    elseif(field STREQUAL "temperature range")
      set(change 11 9 "different temperature range")
    elseif(field STREQUAL "corrected vector")
      set(change 3 3f800000 "corrected vector not bit-identical")
    else()
      set(change 7 42c80000 "inclination differs")
    endif()
    list(GET change 0 index)
    list(GET change 1 value)
    list(GET change 2 complaint)
    string(REPLACE " " ";" fields "${line}")
    list(REMOVE_AT fields ${index})
    list(INSERT fields ${index} ${value})
    list(JOIN fields " " wrong_line)
    if(wrong_line STREQUAL line)
      message(FATAL_ERROR "negative control: could not change the ${field} of '${line}'")
    endif()
    file(WRITE ${WORK}/target_output_corrupted.txt "${before}\n${wrong_line}${after}")
    execute_process(COMMAND ${HOST_CASES} compare ${WORK}/target_output_corrupted.txt
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    if(rc EQUAL 0 OR NOT err MATCHES "${complaint}")
      message(FATAL_ERROR "negative control: the comparison accepted a changed ${field} (${line} "
                          "-> ${wrong_line})")
    endif()
  endforeach()
  message(STATUS "negative control: a changed status fails the comparison, as it must (a "
                 "correction, the table, each temperature table, each generated header), and so "
                 "does a changed temperature range (each temperature table, each generated "
                 "header over temperature), corrected vector and inclination")
else()
  message(FATAL_ERROR "run_firmware_test: STEP must be build, images or qemu")
endif()
