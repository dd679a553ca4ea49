cmake_minimum_required(VERSION 3.25)
project(Tandem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TANDEM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TANDEM_BUILD_BENCHMARKS "Build the Google Benchmark targets" OFF)
option(TANDEM_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(TANDEM_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(TANDEM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TANDEM_BUILD_SERVER "Build the live server, its viewer and tandem serve/perform" ON)

include(cmake/TandemHelpers.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
# Debian's MuJoCo config names /usr/include/libqhull_r: libqhull-dev must be installed
find_package(mujoco 2.2 REQUIRED)
# the CIPC fit (Eq. 6) is a nonlinear least-squares problem: docs/cipc.md says why Ceres
find_package(Ceres 2.1 REQUIRED)

add_subdirectory(src/core)
add_subdirectory(src/anim)
add_subdirectory(src/io)
add_subdirectory(src/control)
add_subdirectory(src/physics)
add_subdirectory(src/models)
add_subdirectory(src/cipc)
add_subdirectory(src/recognition)
add_subdirectory(src/controllers)
add_subdirectory(src/supervisor)
add_subdirectory(src/runtime)
if(TANDEM_BUILD_SERVER)
  find_package(Boost 1.74 REQUIRED)  # Beast and Asio, header-only
  find_package(Threads REQUIRED)
  add_subdirectory(src/server)
endif()
add_subdirectory(apps)
if(TANDEM_BUILD_SERVER)
  add_subdirectory(viewer)
endif()

if(TANDEM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(TANDEM_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(TANDEM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

message(STATUS "Tandem options: TESTS=${TANDEM_BUILD_TESTS} BENCHMARKS=${TANDEM_BUILD_BENCHMARKS} "
               "FUZZERS=${TANDEM_BUILD_FUZZERS} SERVER=${TANDEM_BUILD_SERVER} SANITIZE=${TANDEM_SANITIZE} "
               "WERROR=${TANDEM_WARNINGS_AS_ERRORS} BUILD_TYPE=${CMAKE_BUILD_TYPE}")
