cmake_minimum_required(VERSION 3.22)
project(pulsevs VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The command's engine is a loadable module (tools/), so every library is position
# independent.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PULSEVS_WERROR "Treat warnings as errors" OFF)
option(PULSEVS_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PULSEVS_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PULSEVS_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)

# Warnings for our own targets only (third-party headers are SYSTEM includes).
add_library(pulsevs_warnings INTERFACE)
target_compile_options(pulsevs_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${PULSEVS_WERROR}>:-Werror>)
if(PULSEVS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

enable_testing()
add_subdirectory(core)
add_subdirectory(control)
add_subdirectory(vision)
add_subdirectory(renderer)
add_subdirectory(robot)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(studies)
add_subdirectory(tools)
add_subdirectory(python)
include(cmake/Packaging.cmake)
if(PULSEVS_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# libFuzzer targets of the file readers (clang only; scripts/fuzz.sh builds and runs them).
option(PULSEVS_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(PULSEVS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
