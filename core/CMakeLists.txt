# fpc::core: data model, deep EXR I/O, reference and CPU/CUDA flatten.

set(FPC_CORE_PUBLIC_HEADERS
  include/fpc/band_plan.h
  include/fpc/box.h
  include/fpc/channel.h
  include/fpc/channel_policy.h
  include/fpc/colour_matrix.h
  include/fpc/config.h
  include/fpc/deep_image.h
  include/fpc/deep_merge.h
  include/fpc/deep_stats.h
  include/fpc/error.h
  include/fpc/exec.h
  include/fpc/exr_header.h
  include/fpc/exr_reader.h
  include/fpc/exr_writer.h
  include/fpc/filter.h
  include/fpc/flat_image.h
  include/fpc/flatten.h
  include/fpc/flatten_file.h
  include/fpc/flatten_reference.h
  include/fpc/holdout.h
  include/fpc/resample.h
  include/fpc/subpixel_mask.h
  include/fpc/tidy.h
  include/fpc/validate.h
  include/fpc/detail/sample_math.h
)

set(FPC_CORE_SOURCES
  src/atomic_file.cpp
  src/band_plan.cpp
  src/channel.cpp
  src/deep_chunk_decoder.cpp
  src/deep_flags.cpp
  src/deep_image.cpp
  src/deep_stats.cpp
  src/error.cpp
  src/exec.cpp
  src/exr_header.cpp
  src/exr_reader.cpp
  src/exr_writer.cpp
  src/filter.cpp
  src/flat_image.cpp
  src/flatten.cpp
  src/flatten_reference.cpp
  src/resample_plan.cpp
  src/subpixel_mask.cpp
  src/validate.cpp
  src/channel_groups.cpp
  src/flatten_layout.cpp
  src/cpu/band_access.cpp
  src/cpu/flatten_cpu.cpp
  src/cpu/colour_matrix.cpp
  src/cpu/pixel_composite.cpp
  src/cpu/flatten_filtered.cpp
  src/cpu/resample_cpu.cpp
  src/exec/flatten_file.cpp
  src/channel_policy.cpp
  src/tidy.cpp
  src/deep_merge.cpp
  src/holdout.cpp
  src/cpu/sample_sweep.cpp
)

add_library(fpc_core SHARED ${FPC_CORE_SOURCES} ${FPC_CORE_PUBLIC_HEADERS})
add_library(fpc::core ALIAS fpc_core)
set_target_properties(fpc_core PROPERTIES
  EXPORT_NAME core
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  CXX_VISIBILITY_PRESET default)
target_include_directories(fpc_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fpc_core PRIVATE OpenEXR::OpenEXR TBB::tbb fpc_libdeflate)
fpc_set_warnings(fpc_core)

if(FPC_HAVE_CUDA)
  # .cu files include no OpenEXR C++, Imath or OIIO header: they see plain views only.
  target_sources(fpc_core PRIVATE
    src/cuda/device.cu
    src/cuda/flatten_cuda.cu
    src/cuda/flatten_filtered_cuda.cpp
    src/cuda/resample_cuda.cu
    src/cuda/general_cuda.cu
    src/cuda/holdout_cuda.cu
    src/cuda/sort_cuda.cu
    src/cuda/sweep_cuda.cu
    src/cuda/tidy_cuda.cu
  )
  # Kernels that must round as the CPU does, one operation at a time (nvcc otherwise contracts
  # a * b + c into an fma): the holdout's P - T * share cancels deep in long pixels, so one
  # rounding moved its output by 1e-4 on the device; the 2D gather's narrow radial-lanczos3
  # weights cancel in their normalisation; the tidy shares the holdout's merge.
  set_source_files_properties(src/cuda/holdout_cuda.cu src/cuda/tidy_cuda.cu
    src/cuda/resample_cuda.cu PROPERTIES COMPILE_OPTIONS -fmad=false)
  # Line tables for compute-sanitizer and profilers (no effect on the generated code).
  target_compile_options(fpc_core PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-lineinfo>)
  target_compile_definitions(fpc_core PRIVATE FPC_HAVE_CUDA=1)
  target_compile_options(fpc_core PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--extended-lambda>)
  target_link_libraries(fpc_core PRIVATE CUDA::cudart)
  set_target_properties(fpc_core PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
endif()
