# OpenImageIO adapters: the fpctool command line. OpenImageIO stays out of fpc::core, and out of
# fpctool's own link line: its writers for non-EXR outputs live in a module loaded on first use
# (fpctool/oiio_module_pvt.h says why).

add_library(fpctool_oiio MODULE fpctool/oiio_output.cpp fpctool/oiio_pictures.cpp
  fpctool/oiio_pictures_pvt.h fpctool/output_types.cpp)
set_target_properties(fpctool_oiio PROPERTIES PREFIX "" OUTPUT_NAME "fpctool-oiio"
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(fpctool_oiio PRIVATE fpc::core OpenImageIO::OpenImageIO)
target_link_options(fpctool_oiio PRIVATE -Wl,--no-undefined)
fpc_set_warnings(fpctool_oiio)

# The embedded OpenColorIO config, from its YAML file (tests run ociocheck on that file).
set(_ocio_config ${CMAKE_CURRENT_SOURCE_DIR}/fpctool/fpctool_config.ocio)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_ocio_config})
file(READ ${_ocio_config} FPC_EMBEDDED_OCIO_CONFIG)
configure_file(fpctool/embedded_ocio_config.cpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_ocio_config.cpp @ONLY)

add_executable(fpctool
  fpctool/main.cpp
  fpctool/command_line.cpp
  fpctool/command_line_pvt.h
  fpctool/nearest_name.cpp
  fpctool/nearest_name_pvt.h
  fpctool/stack_checks.cpp
  fpctool/stack_checks_pvt.h
  fpctool/frame_sequence.cpp
  fpctool/frame_sequence_pvt.h
  fpctool/program_runner.cpp
  fpctool/program_runner_pvt.h
  fpctool/frame_runner.cpp
  fpctool/frame_runner_pvt.h
  fpctool/progress.cpp
  fpctool/progress_pvt.h
  fpctool/stack_image.cpp
  fpctool/stack_image_pvt.h
  fpctool/commands_pvt.h
  fpctool/info_command.cpp
  fpctool/stats_command.cpp
  fpctool/flatten_command.cpp
  fpctool/channels_command.cpp
  fpctool/crop_command.cpp
  fpctool/pictures_command.cpp
  fpctool/deep_commands.cpp
  fpctool/colour_command.cpp
  fpctool/colour.cpp
  fpctool/colour_pvt.h
  fpctool/colour_config.cpp
  fpctool/primaries.cpp
  fpctool/primaries_pvt.h
  fpctool/colour_config_pvt.h
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_ocio_config.cpp
  fpctool/output_command.cpp
  fpctool/output_types.cpp
  fpctool/output_types_pvt.h
  fpctool/flat_output.cpp
  fpctool/flat_output_pvt.h
  fpctool/oiio_module.cpp
  fpctool/oiio_module_pvt.h
)
# Headers only (the OpenImageIO version for --version): no OpenImageIO library is linked.
target_include_directories(fpctool PRIVATE
  $<TARGET_PROPERTY:OpenImageIO::OpenImageIO,INTERFACE_INCLUDE_DIRECTORIES>)
# OpenColorIO is linked: it loads in milliseconds (OpenImageIO takes 0.4 s).
target_include_directories(fpctool PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fpctool)
target_link_libraries(fpctool PRIVATE fpc::core TBB::tbb OpenColorIO::OpenColorIO ${CMAKE_DL_LIBS})
add_dependencies(fpctool fpctool_oiio)
fpc_set_warnings(fpctool)
install(TARGETS fpctool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS fpctool_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/fpc)
