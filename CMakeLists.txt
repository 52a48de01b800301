cmake_minimum_required(VERSION 3.22)
project(retarget VERSION 0.1.0 LANGUAGES CXX)

# Distributed spacecraft retargeting subsystem: planner, executor and plant simulator
# talking over Fast DDS. See README.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(RETARGET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RETARGET_UNIT_ONLY "Build only the DDS-free libraries and their unit tests" OFF)
option(RETARGET_BENCHMARKS "Build the benchmarks" ON)
option(RETARGET_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(RETARGET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(RETARGET_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RETARGET_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage for libFuzzer in every library; the harnesses link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(CTest)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(NLopt 2.7 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
if(RETARGET_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
if(NOT RETARGET_UNIT_ONLY)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
endif()

# Path of the source tree's config folder, compiled into the processes as their default.
set(RETARGET_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/config)

add_subdirectory(core)
add_subdirectory(common)
add_subdirectory(plant_sim)
add_subdirectory(planner)
add_subdirectory(executor)
add_subdirectory(tools)
# Deterministic simulation of the request lifecycle (DDS-free, so also in the unit-only and
# sanitizer builds; tests/ itself is added only with DDS).
if(BUILD_TESTING)
  add_subdirectory(tests/simulation)
endif()
if(NOT RETARGET_UNIT_ONLY)
  add_subdirectory(idl)
  add_subdirectory(tests)
endif()

# install(), the build tree's share/retarget/ and `cpack -G DEB` (issue 11).
include(RetargetInstall)
