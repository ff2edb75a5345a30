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

# The building machine's vector instructions (AVX2 and FMA on current x86): the EKS's block algebra
# and the transition derivatives run about 1.3x faster (validation/benchmarks). Eigen's alignment
# stays at 16 bytes, so that objects shared with libraries built without them (FCL's Eigen types)
# keep their layout. Turn it off for binaries that must run on other processors.
option(RHOMP_NATIVE_ARCH "Compile for the instruction set of the building machine (-march=native)" ON)
if(RHOMP_NATIVE_ARCH)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native RHOMP_COMPILER_HAS_MARCH_NATIVE)
  if(RHOMP_COMPILER_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
    add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MAX_STATIC_ALIGN_BYTES=16)
    # GCC 12 flags the dead 4-wide packet branch of Eigen's Vector3d -> VectorXd copies under AVX
    # (-Warray-bounds false positives in Eigen's own headers); the sanitizer builds check bounds.
    add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)
    # On AVX-512 machines GCC 12 warns about the deliberately undefined registers of its own
    # avx512fintrin.h (_mm512_undefined_pd), thousands of times through Eigen: false positives,
    # GCC bug 105593, fixed in GCC 12.3. (The clang build of scripts/test.sh still checks ours.)
    set(gcc_before_12_3 $<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,12.3>>)
    add_compile_options($<${gcc_before_12_3}:-Wno-maybe-uninitialized> $<${gcc_before_12_3}:-Wno-uninitialized>)
  endif()
endif()

# Sanitizer builds (scripts/test.sh): RHOMP_SANITIZE=address,undefined or thread.
# Every target is instrumented, and rhomp::abi hands the flags to the code built against rhomp.
set(RHOMP_SANITIZE "" CACHE STRING "Sanitizers to build with: address,undefined or thread (empty: none)")
# libFuzzer targets (clang): tests/fuzz adds the fuzzers, the sanitizers default to
# AddressSanitizer + UndefinedBehaviorSanitizer, so that one build serves the sanitized test suite
# and the fuzzers. Coverage instrumentation only where the fuzzers' inputs are read (below): in the
# numerical loops it made the sanitized suite about 3x slower.
option(RHOMP_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(RHOMP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RHOMP_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  if(NOT RHOMP_SANITIZE)
    set(RHOMP_SANITIZE address,undefined CACHE STRING "" FORCE)
  endif()
endif()
if(RHOMP_SANITIZE)
  set(RHOMP_SANITIZER_FLAGS -fsanitize=${RHOMP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  set(RHOMP_SANITIZER_LINK_FLAGS -fsanitize=${RHOMP_SANITIZE})
  # clang links its AddressSanitizer runtime statically into executables: the executables that the
  # Python tests start would then meet the shared runtime Python preloads, and code built against
  # rhomp (rhomp::abi) the one librhomp_ode.so needs. All use the shared one.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND RHOMP_SANITIZE MATCHES "address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so
                    OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    get_filename_component(asan_runtime_dir "${asan_runtime}" DIRECTORY)
    list(APPEND RHOMP_SANITIZER_LINK_FLAGS -shared-libasan -Wl,-rpath,${asan_runtime_dir})
  endif()
  add_compile_options(${RHOMP_SANITIZER_FLAGS})
  add_link_options(${RHOMP_SANITIZER_LINK_FLAGS})
endif()

# What code that includes rhomp's headers must be compiled with, rhomp's own and its users'
# (exported as rhomp::abi): C++17, and the instruction set the libraries were built for. Eigen's
# heap allocator follows the instruction set (with AVX it aligns to 32 bytes by hand, without it
# uses malloc), so an Eigen vector allocated in rhomp and freed by its user must see the same one.
add_library(rhomp_abi INTERFACE)
target_compile_features(rhomp_abi INTERFACE cxx_std_17)
if(RHOMP_NATIVE_ARCH AND RHOMP_COMPILER_HAS_MARCH_NATIVE)
  target_compile_options(rhomp_abi INTERFACE -march=native)
  target_compile_definitions(rhomp_abi INTERFACE EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MAX_STATIC_ALIGN_BYTES=16)
endif()
if(RHOMP_SANITIZE)
  target_compile_options(rhomp_abi INTERFACE ${RHOMP_SANITIZER_FLAGS})
  target_link_options(rhomp_abi INTERFACE ${RHOMP_SANITIZER_LINK_FLAGS})
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(GNUInstallDirs)
include(cmake/RhompDependencies.cmake)
include(cmake/RhompWarnings.cmake)

add_subdirectory(solvers)
add_subdirectory(src)
add_subdirectory(validation)  # validation/CMakeLists.txt: the studies behind `rhomp validate`
if(RHOMP_FUZZ)  # the readers of URDFs, meshes, scenarios, scenes and command lines
  foreach(reader IN ITEMS rhomp_robot rhomp_scenario rhomp_command_line)
    target_compile_options(${reader} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
endif()
include(cmake/RhompInstall.cmake)

if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BUILD_TESTING OR RHOMP_FUZZ)
  add_subdirectory(tests/fuzz)  # the fuzz targets: replayed over their corpora by ctest, or libFuzzer
endif()
if(BUILD_BENCHMARKS)
  add_subdirectory(validation/benchmarks)
endif()
