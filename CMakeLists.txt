# crowdrl: distributed actor-learner PPO for robot crowd navigation.
# One library target per folder (learner/ has two); dependencies point one way:
#   env (Eigen + abseil only)
#   proto <- common (files, JSON, locks, metrics, TLS; no env, no config)
#   config_proto, env <- config (the run config and its conversion to env's
#                                parameter structs; no gRPC, no Prometheus)
#   config, common, env <- policy (torch) <- actor, learner <- cli
#   common, proto <- learner_service (no torch, no env) <- learner
#   config, common, env <- experiments (no torch) <- cli
# docs/development.md has the table; tests/include_rules_test.cc enforces it.
cmake_minimum_required(VERSION 3.25)
project(crowdrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(CROWDRL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(CROWDRL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CROWDRL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(CROWDRL_FUZZ "Build the libFuzzer targets (clang; scripts/fuzz.sh)" OFF)
set(CROWDRL_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined or thread (scripts/sanitize.sh)")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# The hot paths (ORCA, env step) need optimisation even in RelWithDebInfo.
string(REPLACE "-O2" "-O3" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")

add_library(crowdrl_warnings INTERFACE)
target_compile_options(crowdrl_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(CROWDRL_WERROR)
  target_compile_options(crowdrl_warnings INTERFACE -Werror)
endif()

if(CROWDRL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CROWDRL_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation everywhere; the fuzz binaries add the driver.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CROWDRL_SANITIZE)
  add_compile_options(-fsanitize=${CROWDRL_SANITIZE} -fno-omit-frame-pointer)
  if(CROWDRL_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)  # a finding fails the test
  endif()
  add_link_options(-fsanitize=${CROWDRL_SANITIZE})
endif()

find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(Torch REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
# oneDNN (libdnnl-dev): the matrix products' kernels (policy/matmul.h). Found
# by file rather than by its CMake package, which demands OpenCL's headers
# for a GPU runtime crowdrl does not use.
find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.h)
find_library(DNNL_LIBRARY NAMES dnnl)
if(NOT DNNL_INCLUDE_DIR OR NOT DNNL_LIBRARY)
  message(FATAL_ERROR "oneDNN not found: install libdnnl-dev (scripts/setup.sh does)")
endif()
add_library(crowdrl_dnnl INTERFACE)
target_include_directories(crowdrl_dnnl SYSTEM INTERFACE ${DNNL_INCLUDE_DIR})
target_link_libraries(crowdrl_dnnl INTERFACE ${DNNL_LIBRARY})

add_subdirectory(proto)
add_subdirectory(common)
add_subdirectory(env)
add_subdirectory(config)
add_subdirectory(policy)
add_subdirectory(predictor)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(experiments)
add_subdirectory(cli)

if(CROWDRL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(CROWDRL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
