# Tests for systems/crowd/: one executable over every *_test.cpp here.
file(GLOB SIMHUMAN_CROWD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(SIMHUMAN_CROWD_TESTS)
  simhuman_test(NAME simhuman_crowd_tests SOURCES ${SIMHUMAN_CROWD_TESTS} DEPS simhuman::crowd simhuman::io simhuman::simulation)
endif()
