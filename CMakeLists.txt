cmake_minimum_required(VERSION 3.22)
project(rhomp VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the per-step loops are what this project is about.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BUILD_TESTING "Build the GoogleTest suite (run with ctest)" ON)
option(BUILD_BENCHMARKS "Build the Google Benchmark programs in validation/benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/RhompDependencies.cmake)
include(cmake/RhompWarnings.cmake)

add_subdirectory(solvers)
add_subdirectory(src)
add_subdirectory(validation)  # validation/CMakeLists.txt: the studies behind `rhomp validate`

if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BUILD_BENCHMARKS)
  add_subdirectory(validation/benchmarks)
endif()
