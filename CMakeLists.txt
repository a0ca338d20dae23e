cmake_minimum_required(VERSION 3.25)
project(calib VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Global settings
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Build speed on small machines (CI has 2 cores and builds the tree three times: gcc,
# ASan + UBSan, TSan). A unity build compiles each target's sources in batches, so Eigen,
# gRPC, CLI11 and GoogleTest headers and their template instantiations are handled once a
# batch instead of once a file; lld links several times faster than GNU ld. Turn the unity
# build off for fast incremental rebuilds of one file (-DCALIB_UNITY_BUILD=OFF).
option(CALIB_UNITY_BUILD "Compile each target's sources in batches (faster full builds)" ON)
option(CALIB_USE_LLD "Link with lld when it is installed" ON)
if(CALIB_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
endif()
if(CALIB_USE_LLD)
  find_program(CALIB_LLD_PROGRAM ld.lld)
  if(CALIB_LLD_PROGRAM)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

option(CALIB_BUILD_TESTS "Build the test suite" ON)
option(CALIB_BUILD_BENCH "Build the benchmarks" ON)
option(CALIB_WERROR "Treat warnings in project code as errors" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CalibWarnings)  # calib_set_warnings(<target>)
include(CalibSanitizers)  # CALIB_SANITIZE, CALIB_FUZZ

# ---------------------------------------------------------------------------
# Dependencies (all from Debian 12 packages; see scripts/install-deps.sh)
# ---------------------------------------------------------------------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(spdlog REQUIRED)
find_package(gRPC CONFIG REQUIRED)  # at the top: calib::base_grpc, server/, client/

# ---------------------------------------------------------------------------
# Project
# ---------------------------------------------------------------------------
# Libraries, in dependency order. Each defines calib::<area>.
foreach(area base cloud feature kinematics urdf dataset sim calibration planning compensation storage report)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/lib/${area}/CMakeLists.txt")
    add_subdirectory(lib/${area})
  endif()
endforeach()

foreach(dir proto server client)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

if(CALIB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # One target a test label: calib_tests_service builds the binaries labelled service,
  # calib_tests_grpc_service those labelled grpc_service (the TSan run builds both,
  # scripts/sanitize.sh).
  foreach(label service grpc_service)
    get_property(binaries GLOBAL PROPERTY CALIB_TESTS_LABEL_${label})
    add_custom_target(calib_tests_${label})
    if(binaries)
      add_dependencies(calib_tests_${label} ${binaries})
    endif()
  endforeach()
endif()

if(CALIB_BUILD_BENCH AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
