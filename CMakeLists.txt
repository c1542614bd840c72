# Dome: acquisition of geometry and BTF appearance with a camera dome.
cmake_minimum_required(VERSION 3.20)
project(Dome VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DOME_NATIVE "Tune for this machine's CPU (-march=native); binaries are then not portable" OFF)
option(DOME_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DOME_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DOME_BUILD_BENCHMARKS "Build the Google Benchmark programs in tests/bench" ON)
# libFuzzer targets of the readers of outside data (tests/fuzz; clang only;
# tests/fuzz/run.sh configures and runs them).
option(DOME_FUZZ "Build the libFuzzer targets in tests/fuzz (with ASan + UBSan)" OFF)
# Unity builds compile a target's sources in batches (CMake's UNITY_BUILD):
# the heavy template headers (Eigen, GoogleTest, nlohmann/json, CLI11) are
# instantiated once per batch instead of once per file, which more than
# halves the builds CI makes on 2 cores. Helpers local to a source file must
# therefore have names unique within their target. OFF for file-by-file
# builds while editing one file.
option(DOME_UNITY_BUILD "Compile each target's sources in batches" ON)
if(DOME_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
endif()

if(DOME_NATIVE)
  add_compile_options(-march=native)
endif()
if(DOME_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DOME_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DOME_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14)")
  endif()
  # Coverage instrumentation everywhere; the fuzzer's main is linked into the
  # fuzz targets alone (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DomeDependencies)

# The version string every tool prints for --version.
configure_file(cli/version.h.in ${CMAKE_BINARY_DIR}/generated/dome/cli/version.h @ONLY)

# Which stage folders to build (all by default; a subset helps while one is being written).
set(DOME_STAGES "acquire;recon;render;btf;eval" CACHE STRING "Stages to build")

add_subdirectory(datasets)
add_subdirectory(cli)
foreach(stage ${DOME_STAGES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
add_subdirectory(cli/dome)

if(DOME_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DOME_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
