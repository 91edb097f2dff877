# A stand-alone project that uses an installed simhuman, as a user's project would.
cmake_minimum_required(VERSION 3.25)
project(simhuman_consumer LANGUAGES CXX)

# Every installed library is a component; asking for them all checks the list.
find_package(simhuman 0.1 REQUIRED COMPONENTS ecs components systems io render simulation)

# The package must come from the prefix under test, not from somewhere else.
if(SIMHUMAN_EXPECTED_PREFIX)
  file(REAL_PATH "${simhuman_DIR}" found)
  file(REAL_PATH "${SIMHUMAN_EXPECTED_PREFIX}" expected)
  string(FIND "${found}" "${expected}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "simhuman found at ${found}, expected under ${expected}")
  endif()
endif()
foreach(lib ecs components systems io render simulation)
  if(NOT TARGET simhuman::${lib})
    message(FATAL_ERROR "the simhuman package does not define simhuman::${lib}")
  endif()
endforeach()

add_executable(simhuman_consumer main.cpp)
# main.cpp uses ecs, simulation and render; systems and io are linked directly too,
# to check that their imported files resolve. render brings libepoxy along through
# the package's PkgConfig::simhuman_epoxy.
target_link_libraries(simhuman_consumer PRIVATE simhuman::ecs simhuman::components simhuman::systems simhuman::io
                                                simhuman::render simhuman::simulation)
if(NOT TARGET PkgConfig::simhuman_epoxy)
  message(FATAL_ERROR "the simhuman package did not re-create PkgConfig::simhuman_epoxy for simhuman::render")
endif()
