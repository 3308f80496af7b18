# The one-definition-rule guard of the run-time kernel choice (src/batch_solver.hpp).
#
#   cmake -DNM=<nm> -DOBJECTS=<the app library's objects> -P check_isa_symbols.cmake
#
# BASELINE is batch_solver.cpp's object; the wider-ISA ones are batch_isa/solver_avx2.cpp's and
# solver_avx512.cpp's, and the session kernels' session_avx2.cpp and session_avx512.cpp
# (solver_sse2, session_sse2 and solver_scalar have the baseline flags).
#
# Every weak function (nm type W) an object compiled for a wider instruction set defines outside
# batch.hpp's per-ISA namespace is an inline function the linker may pick from that object for
# the whole program. BASELINE (compiled with the baseline flags, linked first) must define each
# of them too, so that the kept copy is the baseline one. Fails, listing the missing ones.
foreach(var NM OBJECTS)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_isa_symbols: ${var} not set")
  endif()
endforeach()
set(BASELINE "")
set(ISA_OBJECTS "")
foreach(object IN LISTS OBJECTS)
  get_filename_component(file ${object} NAME)
  if(file MATCHES "^batch_solver\\.cpp\\.o(bj)?$")
    set(BASELINE ${object})
  elseif(file MATCHES "^(solver|session)_avx(2|512)\\.cpp\\.o(bj)?$")
    list(APPEND ISA_OBJECTS ${object})
  endif()
endforeach()
if(NOT BASELINE)
  message(FATAL_ERROR "check_isa_symbols: no batch_solver.cpp object among ${OBJECTS}")
endif()
if(NOT ISA_OBJECTS)
  message(STATUS "check_isa_symbols: no wider-ISA objects in this build, nothing to check")
  return()
endif()

# The names of the symbols `object` defines whose nm type matches `types` (a regex class).
function(symbols object types out)
  execute_process(COMMAND ${NM} --defined-only ${object} OUTPUT_VARIABLE text RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "check_isa_symbols: ${NM} failed on ${object}")
  endif()
  string(REGEX MATCHALL "[^\n]+" lines "${text}")
  set(names "")
  foreach(line IN LISTS lines)
    if(line MATCHES "^[0-9a-fA-F]* +${types} +([^ ]+)$")
      list(APPEND names "${CMAKE_MATCH_1}")
    endif()
  endforeach()
  set(${out} "${names}" PARENT_SCOPE)
endfunction()

symbols(${BASELINE} "[A-Za-z]" baseline)
set(missing "")
set(checked 0)
foreach(object IN LISTS ISA_OBJECTS)
  # What is unique to this object, so harmless: batch.hpp's per-ISA inline namespace
  # ("batch_v1_avx512_fma") and xsimd's templates on this object's own top instruction set
  # (fma3<avx2>, avx512bw). Anything else — xsimd templates on a lower set included — may also
  # be emitted by another object and must have a baseline copy (and cannot, for a wider set's
  # xsimd template: then the check fails, as it should).
  get_filename_component(file ${object} NAME)
  if(file MATCHES "avx512")
    set(own "batch_v1_avx512_fma|8avx512bwE")
  else()
    set(own "batch_v1_avx2_fma|4fma3INS_4avx2E")
  endif()
  symbols(${object} "W" weak)
  # The session kernels (-ffp-contract=off) must inline everything: an inline function they
  # called out of line would be emitted here too, and the linker could keep the solver object's
  # copy of it, compiled with contraction (src/session_kernels.hpp promises the scalar bits).
  if(file MATCHES "^session_" AND weak)
    list(JOIN weak "\n  " text)
    message(FATAL_ERROR "${object} defines weak (inline) functions; the session kernels must "
                        "inline everything:\n  ${text}")
  endif()
  foreach(name IN LISTS weak)
    if(name MATCHES "${own}")
      continue()
    endif()
    math(EXPR checked "${checked} + 1")
    list(FIND baseline "${name}" at)
    if(at EQUAL -1)
      list(APPEND missing "${name} (from ${object})")
    endif()
  endforeach()
endforeach()

if(missing)
  list(JOIN missing "\n  " text)
  message(FATAL_ERROR "Inline functions the wider-ISA kernels emit that ${BASELINE} does not "
                      "(instantiate them there, src/batch_solver.cpp):\n  ${text}")
endif()
message(STATUS "check_isa_symbols: ${checked} shared inline functions, all with a baseline copy")
