# Finds fpc's dependencies (Debian 12 packages; see shared research notes on their quirks).

find_package(OpenEXR 3.1 CONFIG REQUIRED)   # also brings Imath::Imath
find_package(TBB CONFIG REQUIRED)

# libdeflate decodes the zlib streams of deep ZIPS chunks (the reader's fast path). Debian's
# libdeflate-dev ships a .pc file; without one, look for the library and header directly.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBDEFLATE QUIET IMPORTED_TARGET libdeflate)
endif()
if(TARGET PkgConfig::LIBDEFLATE)
  add_library(fpc_libdeflate INTERFACE IMPORTED)
  target_link_libraries(fpc_libdeflate INTERFACE PkgConfig::LIBDEFLATE)
else()
  find_path(FPC_LIBDEFLATE_INCLUDE_DIR libdeflate.h)
  find_library(FPC_LIBDEFLATE_LIBRARY deflate)
  if(NOT FPC_LIBDEFLATE_INCLUDE_DIR OR NOT FPC_LIBDEFLATE_LIBRARY)
    message(FATAL_ERROR "fpc needs libdeflate (Debian: apt-get install libdeflate-dev)")
  endif()
  add_library(fpc_libdeflate UNKNOWN IMPORTED)
  set_target_properties(fpc_libdeflate PROPERTIES
    IMPORTED_LOCATION ${FPC_LIBDEFLATE_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${FPC_LIBDEFLATE_INCLUDE_DIR})
endif()

if(FPC_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
endif()

if(FPC_BUILD_OIIO)
  find_package(OpenImageIO 2.4 CONFIG REQUIRED)
  # Debian's OpenImageIOConfig lists /usr/include/opencv4, which does not exist: drop it, or
  # generation fails as soon as anything links OpenImageIO.
  foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
    get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
    if(_dirs)
      list(REMOVE_ITEM _dirs /usr/include/opencv4)
      set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_dirs}")
    endif()
  endforeach()
  # OpenColorIO 2.1 (fpctool's colour management). Debian installs its CMake config in
  # /usr/share/cmake, which CMake does not search, and that config's prefix logic is wrong
  # (include dir /include): use it only where a sane one is found, else pkg-config's
  # OpenColorIO.pc, which is right.
  find_package(OpenColorIO 2.1 CONFIG QUIET)
  if(NOT TARGET OpenColorIO::OpenColorIO)
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(FPC_OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
    add_library(OpenColorIO::OpenColorIO ALIAS PkgConfig::FPC_OCIO)
  endif()
endif()

# CUDA: AUTO builds the backend whenever nvcc is found, even without a GPU, so it cannot rot.
set(FPC_HAVE_CUDA OFF)
if(NOT FPC_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    set(CMAKE_CUDA_RUNTIME_LIBRARY Shared)
    find_package(CUDAToolkit REQUIRED)
    set(FPC_HAVE_CUDA ON)
  elseif(FPC_CUDA STREQUAL "ON")
    message(FATAL_ERROR "FPC_CUDA=ON but no CUDA compiler was found")
  endif()
endif()
message(STATUS "fpc: CUDA backend ${FPC_HAVE_CUDA} (architectures ${CMAKE_CUDA_ARCHITECTURES})")
