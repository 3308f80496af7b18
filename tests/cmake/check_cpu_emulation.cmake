# One binary for every CPU (docs/batch.md, "Run-time choice"), checked on emulated CPUs:
#
#   cmake -DQEMU=<qemu-x86_64> -DBALCAL=<balcal> -DSAMPLE=<data/sample_turntable.csv>
#         -DWORK=<scratch dir> -P check_cpu_emulation.cmake
#
# Under qemu-user's CPU models the dispatcher must pick the set the model has (Nehalem: sse2, no
# AVX; Haswell: avx2, no AVX-512), the program must run there, and the results must be the bits
# the same set gives natively: `apply` on the sample's readings, `design --isa sse2` (the
# reproducible set) everywhere. A Haswell without MOVBE gets sse2 (the avx2 set's flags allow
# MOVBE). A set the emulated CPU lacks is refused (exit 2). qemu 7.2 emulates no AVX-512: the
# avx512 set is tested natively only (test_batch_avx512, test_batch_solver).
foreach(var QEMU BALCAL SAMPLE WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_cpu_emulation: ${var} not set")
  endif()
endforeach()
file(MAKE_DIRECTORY ${WORK})

set(apply_args apply ${SAMPLE} --cal ${SAMPLE} --method EABC --cal-inclination 1.206)
set(design_args design --inclinations 1,3 --methods ABC,EABC --trials 16 --format csv)

# run(<name> <cpu or "native"> <expected exit code> args...): stdout to WORK/<name>.out.
function(run name cpu expected_rc)
  if(cpu STREQUAL "native")
    set(command ${BALCAL} ${ARGN})
  else()
    set(command ${QEMU} -cpu ${cpu} ${BALCAL} ${ARGN})
  endif()
  execute_process(COMMAND ${command} OUTPUT_FILE ${WORK}/${name}.out ERROR_VARIABLE err
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL expected_rc)
    list(JOIN command " " text)
    message(FATAL_ERROR "${name}: `${text}` exited with ${rc}, expected ${expected_rc}:\n${err}")
  endif()
  set(${name}_err "${err}" PARENT_SCOPE)
endfunction()

function(expect_same a b what)
  file(READ ${WORK}/${a}.out ta)
  file(READ ${WORK}/${b}.out tb)
  if(ta STREQUAL "")
    message(FATAL_ERROR "${a}: empty output")
  endif()
  if(NOT ta STREQUAL tb)
    message(FATAL_ERROR "${what}: ${WORK}/${a}.out and ${WORK}/${b}.out differ")
  endif()
endfunction()

function(expect_err name text)
  string(FIND "${${name}_err}" "${text}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${name}: stderr lacks '${text}':\n${${name}_err}")
  endif()
endfunction()

run(native_sse2 native 0 ${apply_args} --isa sse2)
run(native_avx2 native 0 ${apply_args} --isa avx2)
run(native_design native 0 ${design_args} --isa sse2)

foreach(pair "Nehalem;sse2" "Haswell;avx2")
  list(GET pair 0 cpu)
  list(GET pair 1 isa)
  run(${cpu}_timing ${cpu} 0 ${design_args} --timing)
  expect_err(${cpu}_timing "(${isa} batch solver)")
  run(${cpu}_apply ${cpu} 0 ${apply_args})
  expect_same(${cpu}_apply native_${isa} "apply on ${cpu} (auto = ${isa}) against native --isa ${isa}")
  run(${cpu}_design ${cpu} 0 ${design_args} --isa sse2)
  expect_same(${cpu}_design native_design "design --isa sse2 on ${cpu} against native")
endforeach()

# A CPU with AVX2 and FMA but not the whole of x86-64-v3 (no MOVBE) must not get the avx2 set,
# whose flags allow MOVBE.
run(partial_timing Haswell,-movbe 0 ${design_args} --timing)
expect_err(partial_timing "(sse2 batch solver)")

run(Nehalem_refused Nehalem 2 ${apply_args} --isa avx2)
expect_err(Nehalem_refused "--isa: this CPU cannot run 'avx2' (it runs: auto, sse2, scalar)")
run(Haswell_refused Haswell 2 ${apply_args} --isa avx512)
expect_err(Haswell_refused "--isa: this CPU cannot run 'avx512' (it runs: auto, avx2, sse2, scalar)")

file(REMOVE_RECURSE ${WORK})
message(STATUS "check_cpu_emulation: Nehalem ran sse2, Haswell avx2, Haswell without MOVBE sse2; the native bits")
