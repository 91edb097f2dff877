# Install rules: headers under include/simhuman/<dir>/, the static libraries, and a
# CMake package so another project can find_package(simhuman) and link any of them:
#   simhuman::ecs simhuman::components simhuman::systems simhuman::io
#   simhuman::render (headers in systems/render/) simhuman::simulation (app/sim/simulation.hpp)
# Every library made with simhuman_library() is installed and exported; the list is
# also written into the package config (SIMHUMAN_LIBRARIES there).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(_simhuman_libs GLOBAL PROPERTY SIMHUMAN_LIBRARIES)
install(TARGETS ${_simhuman_libs} EXPORT simhumanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# systems/ includes systems/render/*.hpp; app/'s facade headers are installed by app/.
foreach(dir ecs components systems io)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/simhuman/${dir}
    FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(EXPORT simhumanTargets NAMESPACE simhuman:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/simhuman)

# The exported names (EXPORT_NAME) of the libraries, for the config's component list.
set(SIMHUMAN_EXPORTED_LIBRARIES "")
foreach(t IN LISTS _simhuman_libs)
  get_target_property(_name ${t} EXPORT_NAME)
  list(APPEND SIMHUMAN_EXPORTED_LIBRARIES ${_name})
endforeach()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/simhumanConfig.cmake.in
  ${PROJECT_BINARY_DIR}/simhumanConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/simhuman)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/simhumanConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/simhumanConfig.cmake ${PROJECT_BINARY_DIR}/simhumanConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/SimhumanDependencies.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/simhuman)
