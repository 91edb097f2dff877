# Tests for components/: one executable over every *_test.cpp here.
file(GLOB SIMHUMAN_COMPONENTS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
simhuman_test(NAME simhuman_components_tests SOURCES ${SIMHUMAN_COMPONENTS_TESTS} DEPS simhuman::components)
