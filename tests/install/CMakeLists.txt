# A consumer of the installed balcal package, built with warnings as errors.
cmake_minimum_required(VERSION 3.25)
project(balcal_consumer LANGUAGES CXX)

find_package(balcal 0.1 REQUIRED)

add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE balcal::balcal)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
