# A stand-alone project that uses an installed simhuman, as a user's project would.
cmake_minimum_required(VERSION 3.25)
project(simhuman_consumer LANGUAGES CXX)

find_package(simhuman 0.1 REQUIRED)

# The package must come from the prefix under test, not from somewhere else.
if(SIMHUMAN_EXPECTED_PREFIX)
  file(REAL_PATH "${simhuman_DIR}" found)
  file(REAL_PATH "${SIMHUMAN_EXPECTED_PREFIX}" expected)
  string(FIND "${found}" "${expected}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "simhuman found at ${found}, expected under ${expected}")
  endif()
endif()
foreach(lib ecs components systems io)
  if(NOT TARGET simhuman::${lib})
    message(FATAL_ERROR "the simhuman package does not define simhuman::${lib}")
  endif()
endforeach()

add_executable(simhuman_consumer main.cpp)
# ecs is what main.cpp uses; the others check that their imported files resolve.
target_link_libraries(simhuman_consumer PRIVATE simhuman::ecs simhuman::systems simhuman::io)
