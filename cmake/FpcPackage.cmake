# Installs fpc::core as a CMake package: find_package(fpc) from an installed prefix.
include(CMakePackageConfigHelpers)

install(TARGETS fpc_core EXPORT fpcTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY core/include/fpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT fpcTargets NAMESPACE fpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fpc)

configure_package_config_file(cmake/fpcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/fpcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fpc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/fpcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/fpcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/fpcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fpc)
