# OpenImageIO adapters: the fpctool command line. OpenImageIO stays out of fpc::core.

add_executable(fpctool
  fpctool/main.cpp
  fpctool/command_line.cpp
  fpctool/command_line_pvt.h
  fpctool/commands_pvt.h
  fpctool/info_command.cpp
  fpctool/stats_command.cpp
  fpctool/flatten_command.cpp
  fpctool/flat_output.cpp
  fpctool/flat_output_pvt.h
)
target_link_libraries(fpctool PRIVATE fpc::core OpenImageIO::OpenImageIO TBB::tbb)
fpc_set_warnings(fpctool)
install(TARGETS fpctool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
