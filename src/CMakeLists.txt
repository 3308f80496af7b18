# Non-template code the app needs: CSV, data sets, evaluation, reports, plots, simulator.
file(GLOB balcal_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(balcal_app_sources)
  find_package(fmt REQUIRED)
  add_library(balcal_app STATIC ${balcal_app_sources})
  target_include_directories(balcal_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(balcal_app PUBLIC balcal::balcal balcal_core_instances fmt::fmt PRIVATE balcal_warnings)
endif()
