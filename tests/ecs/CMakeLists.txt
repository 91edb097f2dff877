# Tests for ecs/: one executable over every *_test.cpp here.
file(GLOB SIMHUMAN_ECS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
simhuman_test(NAME simhuman_ecs_tests SOURCES ${SIMHUMAN_ECS_TESTS} DEPS simhuman::ecs simhuman::components)
