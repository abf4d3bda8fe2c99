cmake_minimum_required(VERSION 3.25)
project(labial VERSION 0.1.0 DESCRIPTION "Labial coarticulation: from a stereo corpus to lip and jaw trajectories" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(LABIAL_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(LABIAL_BUILD_TESTS "Build the unit and integration tests" ON)
option(LABIAL_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(LABIAL_FUZZ "Build the libFuzzer targets (clang only)" OFF)

find_program(LABIAL_CCACHE ccache)
if(LABIAL_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${LABIAL_CCACHE}")
  set(CMAKE_C_COMPILER_LAUNCHER "${LABIAL_CCACHE}")
endif()

include(GNUInstallDirs)
include(cmake/LabialHelpers.cmake)
include(cmake/LabialDependencies.cmake)

# Where the real data of ../shared/data sits, for tests that skip when it is absent.
set(LABIAL_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Shared real data for tests")

if(LABIAL_BUILD_TESTS)
  enable_testing()
endif()

# The stages, bottom to top: dependencies point only down this list.
add_subdirectory(core)
add_subdirectory(plot)      # PNG plots for reports (core + OpenCV drawing)
add_subdirectory(capture)
add_subdirectory(tracking)
add_subdirectory(params)
add_subdirectory(training)
add_subdirectory(synthesis)
add_subdirectory(faces)     # exports for talking-head tools (ARKit, MPEG-4 FAP, Rhubarb, glTF)
# Beside the stages: uses only core and the file formats.
add_subdirectory(simulator)
# The main job, joining the stages.
add_subdirectory(pipeline)
# Above them all.
add_subdirectory(cli)
add_subdirectory(corpus_manifest)
# The Python module (pybind11), beside the command line (not in the libFuzzer build).
if(NOT LABIAL_FUZZ)
  add_subdirectory(python)
endif()
if(LABIAL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LABIAL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/labial)
