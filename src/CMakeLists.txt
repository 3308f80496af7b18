# Non-template code the app needs, in rooms (src/README.md): io, sim, study, report, calibration;
# isa below.
set(balcal_app_rooms io sim study report calibration)
set(balcal_app_sources "")
foreach(room IN LISTS balcal_app_rooms)
  file(GLOB room_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  list(APPEND balcal_app_sources ${room_sources})
endforeach()
if(balcal_app_sources)
  find_package(fmt REQUIRED)
  find_package(Threads REQUIRED)

  # The session kernels (sim/session_kernels.hpp) repeat the scalar simulator's roundings lane by
  # lane: no multiply-add may be fused in them, nor anywhere in the simulator's room (random
  # numbers, physics, model file; whatever CMAKE_CXX_FLAGS enables).
  set(balcal_no_contract -ffp-contract=off)
  file(GLOB balcal_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
  set_source_files_properties(${balcal_sim_sources} PROPERTIES COMPILE_OPTIONS "${balcal_no_contract}")
  # The batch solver and the session kernels once per instruction set (cmake/BalcalIsa.cmake),
  # chosen at run time (isa/batch_solver.hpp). After the glob's sources, batch_solver.cpp first:
  # in the archive the baseline object comes before the per-set ones.
  set(balcal_isa_sources ${CMAKE_CURRENT_SOURCE_DIR}/isa/batch_solver.cpp
                         ${CMAKE_CURRENT_SOURCE_DIR}/isa/session_dispatch.cpp)
  balcal_isa_units(balcal_isa_sources TEMPLATE ${CMAKE_CURRENT_SOURCE_DIR}/isa/solver.cpp.in
                   PREFIX isa/solver)
  balcal_isa_units(balcal_isa_sources TEMPLATE ${CMAKE_CURRENT_SOURCE_DIR}/isa/session.cpp.in
                   PREFIX isa/session SIMD_ONLY OPTIONS ${balcal_no_contract})

  add_library(balcal_app STATIC ${balcal_app_sources} ${balcal_isa_sources})
  # src/ is the include root: includes name the room ("io/csv_fields.hpp"). src/isa is on the
  # path only for the generated per-set units (and the bench's kernels, bench/CMakeLists.txt).
  target_include_directories(balcal_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${balcal_isa_header_dir}
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/isa)
  target_include_directories(balcal_app SYSTEM PUBLIC ${balcal_xsimd_includes})
  target_link_libraries(balcal_app PUBLIC balcal::balcal balcal_core_instances fmt::fmt Threads::Threads
    PRIVATE balcal_warnings)
  # Unity build: the sources of one room compiled as one translation unit each, so that the
  # templates they share (fmt, the core, the standard library) are compiled once per room. The
  # units with their own flags (the sim room's -ffp-contract=off, the per-set ISA units) are
  # compiled alone, as CMake does for sources with COMPILE_OPTIONS.
  set_target_properties(balcal_app PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  foreach(room IN ITEMS io study report calibration)
    file(GLOB room_sources ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
    set_source_files_properties(${room_sources} PROPERTIES UNITY_GROUP ${room})
  endforeach()
endif()
