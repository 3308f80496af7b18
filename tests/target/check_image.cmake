# The firmware image check (docs/firmware.md): a linked Cortex-M4F image must contain
#   - no double-precision soft-float routine (__aeabi_d*, __aeabi_f2d, __adddf3, __extendsfdf2…),
#   - no heap (malloc, free, _sbrk, operator new/delete, …),
#   - no exception machinery (__cxa_throw, personality routines, _Unwind_*, type_info, an
#     .ARM.extab section, or an .ARM.exidx entry other than EXIDX_CANTUNWIND).
#
#   cmake -DNM=<arm-none-eabi-nm> -DREADELF=<arm-none-eabi-readelf> -DIMAGE=<file.elf>
#         [-DEXPECT=clean|double|heap|exceptions] -P check_image.cmake
#
# EXPECT=clean (the default) fails on any finding; EXPECT=double, heap or exceptions is a
# negative control: it fails unless that kind of finding is made (the check would catch such
# code).
foreach(var NM READELF IMAGE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_image: ${var} not set")
  endif()
endforeach()
if(NOT DEFINED EXPECT)
  set(EXPECT clean)
endif()
if(NOT EXISTS ${IMAGE})
  message(FATAL_ERROR "check_image: ${IMAGE} does not exist")
endif()

execute_process(COMMAND ${NM} ${IMAGE} OUTPUT_VARIABLE symbols RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_image: ${NM} ${IMAGE} failed")
endif()
string(REPLACE "\n" ";" symbols "${symbols}")

set(double_pattern "^(__aeabi_d[a-z0-9]+|__aeabi_[a-z0-9]+2d|__aeabi_cd[a-z0-9]+|__[a-z]+df[0-9]|__[a-z]+df(si|di|sf)|__[a-z]+(si|di|sf)df|__unorddf2)$")
set(heap_pattern "^(_?malloc(_r)?|_?free(_r)?|_?calloc(_r)?|_?realloc(_r)?|_malloc_r|_sbrk(_r)?|sbrk|_Zn[wa][jm].*|_Zd[la]P.*|__cxa_allocate_exception)$")
set(exceptions_pattern "^(__cxa_(throw|begin_catch|end_catch|rethrow|allocate_exception)|__gxx_personality_v0|__aeabi_unwind_cpp_pr[0-9]|_Unwind_.*|__cxa_call_unexpected|_ZTI.*|_ZTS.*)$")

set(findings_double "")
set(findings_heap "")
set(findings_exceptions "")
foreach(line IN LISTS symbols)
  # "<address> <type> <name>" or "         U <name>"
  string(REGEX REPLACE "^[0-9a-fA-F]* *[A-Za-z] " "" name "${line}")
  if(name STREQUAL "")
    continue()
  endif()
  foreach(kind double heap exceptions)
    if(name MATCHES "${${kind}_pattern}")
      list(APPEND findings_${kind} ${name})
    endif()
  endforeach()
endforeach()

execute_process(COMMAND ${READELF} -S -W ${IMAGE} OUTPUT_VARIABLE sections)
if(sections MATCHES "\\.ARM\\.extab +PROGBITS +[0-9a-f]+ +[0-9a-f]+ +0*[1-9a-f]")
  list(APPEND findings_exceptions ".ARM.extab section")
endif()
execute_process(COMMAND ${READELF} -u ${IMAGE} OUTPUT_VARIABLE unwind)
string(REPLACE "\n" ";" unwind "${unwind}")
foreach(line IN LISTS unwind)
  if(line MATCHES "^(0x[0-9a-f]+ <[^>]*>): (.*)$" AND NOT CMAKE_MATCH_2 MATCHES "cantunwind")
    list(APPEND findings_exceptions "unwind entry ${CMAKE_MATCH_1}")
  endif()
endforeach()

get_filename_component(image_name ${IMAGE} NAME)
set(report "")
foreach(kind double heap exceptions)
  list(REMOVE_DUPLICATES findings_${kind})
  if(findings_${kind})
    list(JOIN findings_${kind} ", " text)
    string(APPEND report "\n  ${kind}: ${text}")
  endif()
endforeach()

if(EXPECT STREQUAL "clean")
  if(report)
    message(FATAL_ERROR "${image_name}: the firmware image must have no soft double, heap or "
                        "exception code, it has:${report}")
  endif()
  message(STATUS "${image_name}: no soft double, no heap, no exception tables")
elseif(EXPECT MATCHES "^(double|heap|exceptions)$")
  if(NOT findings_${EXPECT})
    message(FATAL_ERROR "${image_name}: negative control: the check found no ${EXPECT} code in an "
                        "image built to contain it (the check would miss it)")
  endif()
  list(JOIN findings_${EXPECT} ", " text)
  message(STATUS "${image_name}: negative control caught, as it must: ${EXPECT}: ${text}")
else()
  message(FATAL_ERROR "check_image: EXPECT must be clean, double, heap or exceptions")
endif()
