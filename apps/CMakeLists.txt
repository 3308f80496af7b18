# The balcal command-line app: main in balcal.cpp, one cmd_<name>.cpp per sub-command.
file(GLOB balcal_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/balcal.cpp)
  find_package(CLI11 REQUIRED)
  add_executable(balcal_cli ${balcal_cli_sources})
  # One translation unit (a unity build): every command instantiates CLI11's and fmt's templates,
  # which then are compiled once instead of once per object.
  set_target_properties(balcal_cli PROPERTIES OUTPUT_NAME balcal UNITY_BUILD ON
    UNITY_BUILD_BATCH_SIZE 0)
  target_link_libraries(balcal_cli PRIVATE balcal_app CLI11::CLI11 balcal_warnings)
  target_compile_definitions(balcal_cli PRIVATE BALCAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  if(BALCAL_PCH)
    # CLI11 alone is about 3 s of parsing in each of these objects (the top CMakeLists.txt).
    target_precompile_headers(balcal_cli PRIVATE <CLI/CLI.hpp> <fmt/format.h> [["balcal/balcal.hpp"]]
      <iostream> <sstream> <string> <vector>)
  endif()
  install(TARGETS balcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
