# Tests for app/: run the built simhuman executable and check its output and exit codes.
simhuman_test(NAME simhuman_app_tests SOURCES cli_test.cpp sim_test.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(simhuman_app_tests PRIVATE
  SIMHUMAN_EXE="$<TARGET_FILE:simhuman>"
  SIMHUMAN_VERSION="${PROJECT_VERSION}")
add_dependencies(simhuman_app_tests simhuman)
