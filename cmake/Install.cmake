# Install rules: headers under include/simhuman/<lib>/, the static libraries, and a
# CMake package so another project can find_package(simhuman) and link simhuman::ecs.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(_simhuman_libs GLOBAL PROPERTY SIMHUMAN_LIBRARIES)
install(TARGETS ${_simhuman_libs} EXPORT simhumanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(dir ecs components systems io)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/simhuman/${dir}
    FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(EXPORT simhumanTargets NAMESPACE simhuman:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/simhuman)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/simhumanConfig.cmake.in
  ${PROJECT_BINARY_DIR}/simhumanConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/simhuman)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/simhumanConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/simhumanConfig.cmake ${PROJECT_BINARY_DIR}/simhumanConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/simhuman)
