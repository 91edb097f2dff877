# Tests for app/: run the built simhuman executable and check its output and exit codes.
simhuman_test(NAME simhuman_app_tests SOURCES cli_test.cpp sim_test.cpp bodygen_cli_test.cpp demo_test.cpp gait_test.cpp render_cli_test.cpp
  crowd_video_cli_test.cpp crowd_checkpoint_cli_test.cpp mocap_cli_test.cpp gltf_import_cli_test.cpp DEPS nlohmann_json::nlohmann_json)

# The facade (app/sim/simulation.hpp), linked as a library.
simhuman_test(NAME simhuman_simulation_tests SOURCES simulation_test.cpp DEPS simhuman::simulation)
target_compile_definitions(simhuman_app_tests PRIVATE
  SIMHUMAN_EXE="$<TARGET_FILE:simhuman>"
  SIMHUMAN_VERSION="${PROJECT_VERSION}")
add_dependencies(simhuman_app_tests simhuman)

# The viewer's actions (app/viewer.cpp), compiled in directly, and a smoke test of
# `simhuman view` under xvfb-run.
simhuman_test(NAME simhuman_viewer_tests
  SOURCES viewer_test.cpp ${PROJECT_SOURCE_DIR}/app/viewer.cpp ${PROJECT_SOURCE_DIR}/app/render_scene.cpp
          ${PROJECT_SOURCE_DIR}/app/crowd_view.cpp
  DEPS simhuman::simulation simhuman::crowd simhuman::render simhuman::io simhuman::systems)
target_include_directories(simhuman_viewer_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(simhuman_viewer_tests PRIVATE SIMHUMAN_EXE="$<TARGET_FILE:simhuman>")
add_dependencies(simhuman_viewer_tests simhuman)

# The facade's example program (app/examples), built and run: it exits non-zero
# when the human did not walk, turn and reach as told.
add_test(NAME Examples.HelloHuman COMMAND hello_human ${PROJECT_SOURCE_DIR}/data)
set_tests_properties(Examples.HelloHuman PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "^.*ok\n$")
# The composition example: plugins plus its own greeting system, in strict mode.
add_test(NAME Examples.Greeting COMMAND greeting ${PROJECT_SOURCE_DIR}/data)
set_tests_properties(Examples.Greeting PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "^.*ok\n$")

# glTF export (app/cmd_export.cpp) checked by the Khronos glTF-Validator (npm,
# installed into the build tree by the script on first use).
add_test(NAME Gltf.ExportsPassTheKhronosValidator
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/gltf_validate.sh $<TARGET_FILE:simhuman> ${PROJECT_BINARY_DIR}/npm ${PROJECT_SOURCE_DIR})
set_tests_properties(Gltf.ExportsPassTheKhronosValidator PROPERTIES TIMEOUT 600)

# The browser viewer (web/viewer/) playing an exported run in headless Chromium
# (Debian's chromium, puppeteer-core and three.js from npm into the build tree).
add_test(NAME Web.ViewerPlaysAnExportedRunInChromium
  COMMAND ${PROJECT_SOURCE_DIR}/tests/web/viewer_test.sh $<TARGET_FILE:simhuman> ${PROJECT_BINARY_DIR}/npm
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/web-test)
set_tests_properties(Web.ViewerPlaysAnExportedRunInChromium PROPERTIES TIMEOUT 600)
