find_package(Catch2 2.13 REQUIRED)

# One Catch2 executable per test source; each registered with ctest under its own name.
add_library(balcal_catch_main STATIC catch_main.cpp)
target_link_libraries(balcal_catch_main PUBLIC Catch2::Catch2)

function(balcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
  if(NOT ARG_SOURCES)
    set(ARG_SOURCES ${name}.cpp)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE balcal::balcal balcal_catch_main balcal_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS}
    BALCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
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

# CLI tests run the balcal executable.
foreach(t IN ITEMS test_cli test_bad_input)
  if(TARGET ${t} AND TARGET balcal_cli)
    target_compile_definitions(${t} PRIVATE BALCAL_CLI="$<TARGET_FILE:balcal_cli>")
    add_dependencies(${t} balcal_cli)
  endif()
endforeach()

# The installed package works for a consumer project (find_package(balcal 0.1)).
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_install_test.cmake)

# The README's C++ example compiles and runs: its first ```cpp block is extracted at configure time.
file(READ ${PROJECT_SOURCE_DIR}/README.md balcal_readme)
string(REGEX MATCH "```cpp\n([^`]*)```" balcal_readme_block "${balcal_readme}")
if(NOT CMAKE_MATCH_1)
  message(FATAL_ERROR "README.md has no ```cpp example block")
endif()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/readme_example.cpp "${CMAKE_MATCH_1}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
add_executable(readme_example ${CMAKE_CURRENT_BINARY_DIR}/readme_example.cpp)
target_link_libraries(readme_example PRIVATE balcal::balcal balcal_warnings)
add_test(NAME readme_example COMMAND readme_example)
