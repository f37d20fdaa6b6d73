# cms-ik: real-time inverse kinematics for a robot-arm motion simulator.
# Top-level build: the portable core, the firmware executable and the tests.
cmake_minimum_required(VERSION 3.25)
project(cms_ik VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CMS_BUILD_TESTS "Build the test suite" ON)
option(CMS_WERROR "Treat warnings in project code as errors" ON)
option(CMS_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(cms_warnings)
include(cms_sanitize)  # CMS_SANITIZE (preset asan)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(CMS_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CMS_BUILD_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Coverage feedback for libFuzzer in every library the fuzz targets link. Linking with
  # it too pulls in the sanitizer runtime that defines the coverage hooks, so the
  # ordinary executables of the same tree still link (with or without ASan).
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(host_sim)  # cms-host-sim: the six CiA 402 drives on a CAN bus
add_subdirectory(bench)  # empty unless -DCMS_BUILD_BENCH=ON (option declared there)

if(CMS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CMS_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
