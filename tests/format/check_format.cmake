# The format_check test: every C++ source of the repository is formatted as .clang-format says
# (clang-format 14, as Debian 12 ships it). Fails on drift, naming the files and the fix
# (scripts/format). Skipped, with a message, where clang-format 14 or git is missing.
#
#   cmake -DSOURCE_DIR=<repo> [-DCLANG_FORMAT=<program>] -P check_format.cmake
#
# Files: the tracked *.cpp/*.hpp/*.h under include/ src/ apps/ tests/ bench/ (git ls-files, so a
# colleague's untracked work in progress is not judged), less those listed in
# tests/format/pending.txt (files not yet reformatted; kept empty once they are).
cmake_minimum_required(VERSION 3.25)

if(NOT CLANG_FORMAT)
  find_program(CLANG_FORMAT NAMES clang-format-14 clang-format)
endif()
if(NOT CLANG_FORMAT)
  message("format check skipped: clang-format not found (scripts/bootstrap installs it)")
  return()
endif()
execute_process(COMMAND ${CLANG_FORMAT} --version OUTPUT_VARIABLE version_text)
if(NOT version_text MATCHES "version 14\\.")
  string(STRIP "${version_text}" version_text)
  message("format check skipped: the format is defined by clang-format 14; found '${version_text}'")
  return()
endif()
find_program(GIT git)
if(NOT GIT OR NOT EXISTS ${SOURCE_DIR}/.git)
  message("format check skipped: not a git work tree, or git not found")
  return()
endif()

execute_process(COMMAND ${GIT} ls-files -- "*.cpp" "*.hpp" "*.h"
                WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE tracked RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "git ls-files failed in ${SOURCE_DIR}")
endif()
string(REPLACE "\n" ";" tracked "${tracked}")

set(pending "")
if(EXISTS ${SOURCE_DIR}/tests/format/pending.txt)
  file(STRINGS ${SOURCE_DIR}/tests/format/pending.txt pending REGEX "^[^#]")
endif()

set(files "")
set(skipped "")
foreach(f IN LISTS tracked)
  if(NOT f MATCHES "^(include|src|apps|tests|bench)/")
    continue()
  endif()
  if(f IN_LIST pending)
    list(APPEND skipped ${f})
    continue()
  endif()
  if(EXISTS ${SOURCE_DIR}/${f})  # a tracked file deleted in the work tree
    list(APPEND files ${f})
  endif()
endforeach()
if(skipped)
  list(JOIN skipped ", " skipped_text)
  message("format check: not checked (tests/format/pending.txt): ${skipped_text}")
endif()

execute_process(COMMAND ${CLANG_FORMAT} --style=file --dry-run --Werror ${files}
                WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE rc ERROR_VARIABLE diagnostics)
list(LENGTH files count)
if(NOT rc EQUAL 0)
  # One diagnostic per drifted line; name each file once.
  string(REGEX MATCHALL "[^\n:]+:[0-9]+:[0-9]+: error" where "${diagnostics}")
  set(drifted "")
  foreach(w IN LISTS where)
    string(REGEX REPLACE ":[0-9]+:[0-9]+: error$" "" w "${w}")
    list(APPEND drifted ${w})
  endforeach()
  list(REMOVE_DUPLICATES drifted)
  list(JOIN drifted "\n  " drifted_text)
  message(FATAL_ERROR "format drift in these files (run scripts/format, or "
                      "clang-format -i FILE):\n  ${drifted_text}")
endif()
message("format check: ${count} files formatted as .clang-format says")
