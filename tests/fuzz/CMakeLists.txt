# libFuzzer targets (issue 6; docs/reliability.md). Configured by the `fuzz` preset: clang with
# -fsanitize=fuzzer-no-link,address,undefined on every object, and -fsanitize=fuzzer on the two
# executables, which brings libFuzzer's main. Asserts stay on (no NDEBUG), Eigen's included.
#   fuzz_csv   the CSV reader, dataset, evaluation, reports and calibration export
#   fuzz_core  calibrate / apply / solve / statistics of the header-only core
# Seed corpora: tests/fuzz/corpus/<target>/. scripts/fuzz builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BALCAL_BUILD_FUZZERS needs clang (libFuzzer): use the fuzz preset")
endif()

# fuzz_core.cpp twice, the float half apart (BALCAL_FUZZ_CORE_FLOAT): each half instantiates the
# core for one scalar type, and in one object they were the fuzz build's longest compile.
add_library(fuzz_core_float OBJECT fuzz_core.cpp)
target_link_libraries(fuzz_core_float PRIVATE balcal::balcal balcal_warnings)
target_compile_definitions(fuzz_core_float PRIVATE BALCAL_FUZZ_CORE_FLOAT)
add_executable(fuzz_core fuzz_core.cpp $<TARGET_OBJECTS:fuzz_core_float>)
target_link_libraries(fuzz_core PRIVATE balcal::balcal balcal_warnings)
target_link_options(fuzz_core PRIVATE -fsanitize=fuzzer)

# Only the app sources the stats pipeline needs (not the whole balcal_app: the fuzz build stays
# small). A link error here means the pipeline gained a source file: add it.
find_package(fmt REQUIRED)
set(balcal_fuzz_app_sources io/csv_fields.cpp io/csv_pieces.cpp io/output_file.cpp
    io/shortest_text.cpp io/turntable_csv.cpp io/dataset.cpp io/temperature_groups.cpp
    io/json_writer.cpp
    study/evaluate.cpp report/report.cpp report/text_table.cpp calibration/calibration_export.cpp)
list(TRANSFORM balcal_fuzz_app_sources PREPEND ${PROJECT_SOURCE_DIR}/src/)
add_executable(fuzz_csv fuzz_csv.cpp ${balcal_fuzz_app_sources})
target_include_directories(fuzz_csv PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fuzz_csv PRIVATE balcal::balcal fmt::fmt balcal_warnings)
target_link_options(fuzz_csv PRIVATE -fsanitize=fuzzer)
