cmake_minimum_required(VERSION 3.25)
# C is enabled because ITK's HDF5 lookup needs it.
project(mrnav VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MRNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MRNAV_BUILD_BENCH "Build the benchmarks in bench/ (needs ITK for the peer runs)" ON)
option(MRNAV_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang; CI does not build them)" OFF)

find_program(MRNAV_CCACHE ccache)
if(MRNAV_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${MRNAV_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MRNAV_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(MrnavTarget)
include(EmbeddedText)

# Modules, in the one direction of dependency (ARCHITECTURE.md):
# core <- classify <- mri <- sim <- tools, core <- register <- tools.
# A module links only what stands left of it.
add_subdirectory(core)
add_subdirectory(classify)
add_subdirectory(mri)
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(register)
add_subdirectory(runs)
add_subdirectory(tools)

if(MRNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MRNAV_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
