# GoogleTest suite: each test case is its own CTest entry (gtest_discover_tests).
include(GoogleTest)

set(FPC_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

# fpc_add_test(<name> SOURCES <files...> [LIBS <targets...>])
function(fpc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE fpc::core fpc_test_support GTest::gtest_main ${T_LIBS})
  fpc_set_warnings(${name})
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES ENVIRONMENT "FPC_TEST_DATA=${FPC_TEST_DATA_DIR}"
    # A hang fails its test in minutes instead of CTest's default 25.
    TIMEOUT 300
    DISCOVERY_TIMEOUT 60)
endfunction()

add_library(fpc_test_support STATIC support/test_support.cpp support/run_program.cpp
  support/random_deep.cpp support/random_suites.cpp support/subpixel_samples.cpp)
target_include_directories(fpc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(fpc_test_support PUBLIC fpc::core GTest::gtest)
target_compile_definitions(fpc_test_support PUBLIC FPC_TEST_DATA_DIR="${FPC_TEST_DATA_DIR}")
fpc_set_warnings(fpc_test_support)

fpc_add_test(core_model_test SOURCES core/channel_test.cpp)
fpc_add_test(validate_test SOURCES core/validate_test.cpp)
fpc_add_test(flatten_reference_test SOURCES core/flatten_reference_test.cpp)
fpc_add_test(flatten_test SOURCES core/flatten_test.cpp)
fpc_add_test(channel_policy_test SOURCES core/channel_policy_test.cpp)
fpc_add_test(flatten_modes_test SOURCES core/flatten_modes_test.cpp)
fpc_add_test(deep_merge_test SOURCES core/deep_merge_test.cpp)
fpc_add_test(holdout_test SOURCES core/holdout_test.cpp)
fpc_add_test(invalid_policy_test SOURCES core/invalid_policy_test.cpp)
fpc_add_test(deep_stats_test SOURCES core/deep_stats_test.cpp)
fpc_add_test(flatten_files_test SOURCES core/flatten_files_test.cpp)
fpc_add_test(band_plan_test SOURCES core/band_plan_test.cpp)
fpc_add_test(exr_io_test SOURCES core/exr_io_test.cpp LIBS OpenEXR::OpenEXR)
fpc_add_test(subpixel_mask_test SOURCES core/subpixel_mask_test.cpp)
fpc_add_test(colour_matrix_test SOURCES core/colour_matrix_test.cpp)
# Tidy, filters and resampling against OpenImageIO (its deep tidy, Filter2D and resize, and
# stock oiiotool run by the test, from openimageio-tools): built with the OpenImageIO parts
# (FPC_BUILD_OIIO).
if(TARGET OpenImageIO::OpenImageIO)
  fpc_add_test(tidy_test SOURCES core/tidy_test.cpp LIBS OpenImageIO::OpenImageIO)
  fpc_add_test(filter_test SOURCES core/filter_test.cpp LIBS OpenImageIO::OpenImageIO)
  fpc_add_test(resample_test SOURCES core/resample_test.cpp LIBS OpenImageIO::OpenImageIO)
  fpc_add_test(flatten_filtered_test SOURCES core/flatten_filtered_test.cpp)
  target_compile_definitions(flatten_filtered_test PRIVATE
    OIIOTOOL_PATH="$<TARGET_FILE:OpenImageIO::oiiotool>")
endif()
if(TARGET fpctool)
  # The CLI tests drive the built fpctool and compare with stock tools (oiiotool, ocioconvert).
  add_library(fpc_cli_test_support STATIC cli/cli_test_support.cpp)
  target_link_libraries(fpc_cli_test_support PUBLIC fpc_test_support)
  target_compile_definitions(fpc_cli_test_support PUBLIC FPCTOOL_PATH="$<TARGET_FILE:fpctool>"
    OIIOTOOL_PATH="$<TARGET_FILE:OpenImageIO::oiiotool>")
  fpc_set_warnings(fpc_cli_test_support)
  foreach(_cli_test fpctool_test fpctool_commands_test fpctool_pictures_test fpctool_colour_test
    fpctool_deep_test fpctool_aspect_test)
    fpc_add_test(${_cli_test} SOURCES cli/${_cli_test}.cpp
      LIBS fpc_cli_test_support OpenImageIO::OpenImageIO)
    add_dependencies(${_cli_test} fpctool)
  endforeach()
  target_link_libraries(fpctool_colour_test PRIVATE OpenColorIO::OpenColorIO)
  target_compile_definitions(fpctool_colour_test PRIVATE
    FPCTOOL_OCIO_CONFIG="${PROJECT_SOURCE_DIR}/oiio-plugin/fpctool/fpctool_config.ocio")
endif()

# GPU tests (tests/gpu): the CUDA flatten against the reference; they skip without a device.
if(FPC_HAVE_CUDA)
  fpc_add_test(flatten_cuda_test SOURCES gpu/flatten_cuda_test.cpp gpu/flatten_modes_cuda_test.cpp
    gpu/tidy_cuda_test.cpp gpu/holdout_cuda_test.cpp gpu/resample_cuda_test.cpp
    gpu/flatten_filtered_cuda_test.cpp gpu/colour_matrix_cuda_test.cpp gpu/mask_copy_cuda_test.cpp)
  target_include_directories(flatten_cuda_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
endif()
fpc_add_test(deep_chunk_decoder_test SOURCES core/deep_chunk_decoder_test.cpp LIBS OpenEXR::OpenEXR)
target_include_directories(deep_chunk_decoder_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# The sample generators (tests/samples), when they are built.
if(TARGET fpc-sweep)
  add_subdirectory(samples)
endif()

# The installed package: cmake --install, then a consumer built with find_package(fpc).
add_test(NAME InstallPackage.ConsumerBuildsAgainstInstalledTree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/scratch/install)
