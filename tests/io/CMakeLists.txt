# Tests for io/: one executable over every *_test.cpp here.
file(GLOB SIMHUMAN_IO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(SIMHUMAN_IO_TESTS)
  simhuman_test(NAME simhuman_io_tests SOURCES ${SIMHUMAN_IO_TESTS} DEPS simhuman::io)
  # plot_test.cpp reads the PNGs back with stb_image (libstb-dev; io/ found the folder).
  target_include_directories(simhuman_io_tests PRIVATE ${SIMHUMAN_STB_INCLUDE})
endif()

# `simhuman info` (app/cmd_info.cpp) shows what the io readers produce; this test runs
# the built program on the data here. Separate from simhuman_io_tests, which needs
# only the library.
if(TARGET simhuman)
  find_package(nlohmann_json 3 REQUIRED)
  simhuman_test(NAME simhuman_info_cli_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli_info.cpp
                DEPS simhuman::io nlohmann_json::nlohmann_json)
  target_compile_definitions(simhuman_info_cli_tests PRIVATE SIMHUMAN_EXE="$<TARGET_FILE:simhuman>")
  add_dependencies(simhuman_info_cli_tests simhuman)
endif()
