cmake_minimum_required(VERSION 3.25)
project(foresight VERSION 0.1.0 LANGUAGES CXX)

# Options (all prefixed FORESIGHT_).
option(FORESIGHT_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(FORESIGHT_BUILD_TESTS "Build the GoogleTest suites" ON)
set(FORESIGHT_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ForesightCompileOptions)
include(ForesightDependencies)
if(FORESIGHT_BUILD_TESTS)
  include(ForesightTesting)
endif()

# Modules in dependency order (DESIGN.md §2); each folder is one library.
add_subdirectory(models)
add_subdirectory(drivers)
add_subdirectory(sim_hil)
add_subdirectory(anytime_mcts)
add_subdirectory(bench)
add_subdirectory(apps)
if(FORESIGHT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
