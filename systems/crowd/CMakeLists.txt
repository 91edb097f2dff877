# simhuman::crowd — crowds of full humans on a floor plan: the navigation mesh
# (Recast builds it, Detour answers path queries; Debian librecast-dev, which ships
# no CMake package, so the libraries are found by name), reciprocal avoidance
# (ORCA) over a spatial grid, and the crowd's systems and plugin.
find_path(SIMHUMAN_RECAST_INCLUDE recastnavigation/Recast.h REQUIRED)
find_library(SIMHUMAN_RECAST_LIBRARY Recast REQUIRED)
find_library(SIMHUMAN_DETOUR_LIBRARY Detour REQUIRED)
file(GLOB SIMHUMAN_CROWD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
simhuman_library(NAME crowd SOURCES ${SIMHUMAN_CROWD_SOURCES} DEPS simhuman::systems simhuman::io simhuman::components simhuman::ecs)
if(SIMHUMAN_CROWD_SOURCES)
  target_include_directories(simhuman_crowd SYSTEM PRIVATE ${SIMHUMAN_RECAST_INCLUDE}/recastnavigation)
  target_link_libraries(simhuman_crowd PRIVATE ${SIMHUMAN_RECAST_LIBRARY} ${SIMHUMAN_DETOUR_LIBRARY})
endif()
add_subdirectory(mpi)
