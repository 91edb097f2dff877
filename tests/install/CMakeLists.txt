# Install + consumer test: installs this build tree into a fresh prefix, then
# configures, builds and runs tests/install/consumer, a separate CMake project that
# uses find_package(simhuman REQUIRED COMPONENTS ...) and links every library.
set(_san_flags "")
if(SIMHUMAN_SANITIZE)
  set(_san_flags "-fsanitize=address,undefined -fno-omit-frame-pointer")
elseif(SIMHUMAN_TSAN)
  set(_san_flags "-fsanitize=thread -fno-omit-frame-pointer")
endif()

add_test(NAME simhuman_install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSIMHUMAN_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DBUILD_TYPE=$<CONFIG>
    -DEXTRA_FLAGS=${_san_flags}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install_test.cmake)
set_tests_properties(simhuman_install_consumer PROPERTIES TIMEOUT 300 LABELS install)
