# The GoogleTest suite. tests/ mirrors the source tree: ecs/world.hpp is tested by
# tests/ecs/world_test.cpp. One test executable per library directory.
find_package(GTest REQUIRED)
include(GoogleTest)

# simhuman_test(NAME <exe> SOURCES ... DEPS ...)
function(simhuman_test)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${A_NAME} PRIVATE SIMHUMAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               SIMHUMAN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  simhuman_warnings(${A_NAME})
  gtest_discover_tests(${A_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

add_subdirectory(ecs)
add_subdirectory(components)
add_subdirectory(systems)
add_subdirectory(io)
add_subdirectory(app)
add_subdirectory(install)
add_subdirectory(docs)
