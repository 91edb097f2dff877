# Tests for systems/render/: headless OpenGL through EGL. They fail (not skip) when
# no context can be made: CI machines have Mesa's llvmpipe (scripts/deps.sh).
find_path(SIMHUMAN_STB_TEST_INCLUDE stb/stb_image.h REQUIRED)
simhuman_test(NAME simhuman_render_tests SOURCES render_test.cpp DEPS simhuman::render simhuman::io)
target_include_directories(simhuman_render_tests PRIVATE ${SIMHUMAN_STB_TEST_INCLUDE})
target_compile_definitions(simhuman_render_tests PRIVATE SIMHUMAN_EXE="$<TARGET_FILE:simhuman>")
add_dependencies(simhuman_render_tests simhuman)
# Floor plans and the overview camera: a small executable of its own.
simhuman_test(NAME simhuman_plan_render_tests SOURCES plan_render_test.cpp DEPS simhuman::render)
