# Tests for io/: one executable over every *_test.cpp here.
file(GLOB SIMHUMAN_IO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(SIMHUMAN_IO_TESTS)
  simhuman_test(NAME simhuman_io_tests SOURCES ${SIMHUMAN_IO_TESTS} DEPS simhuman::io)
endif()
