cmake_minimum_required(VERSION 3.25)

# Must be set before project(): project(... CUDA) would fill in nvcc's default (75).
if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
  set(CMAKE_CUDA_ARCHITECTURES 90)
endif()

project(fpc VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "Fragment-parallel deep compositing for OpenEXR deep images")

set(FPC_CUDA AUTO CACHE STRING "Build the CUDA backend: AUTO (when nvcc is found), ON or OFF")
set_property(CACHE FPC_CUDA PROPERTY STRINGS AUTO ON OFF)
option(FPC_WERROR "Treat compiler warnings as errors" OFF)
option(FPC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FPC_BUILD_OIIO "Build fpctool and the OpenImageIO plugin (needs OpenImageIO)" ON)
option(FPC_BUILD_SAMPLES "Build the sample generators" ON)
option(FPC_BUILD_BENCH "Build the benchmarks" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FpcWarnings)
include(FpcDependencies)

# Binaries find libfpc_core and each other in the build tree and, once installed, in ../lib.
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_subdirectory(core)
if(FPC_BUILD_OIIO)
  add_subdirectory(oiio-plugin)
endif()
if(FPC_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()
if(FPC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(FpcPackage)
