# Google Benchmark suite: one binary, simhuman-bench; `make bench` prints the figures.
# render_bench.cpp draws through a headless EGL context (simhuman::render).
find_package(benchmark REQUIRED)
file(GLOB SIMHUMAN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(simhuman-bench ${SIMHUMAN_BENCH_SOURCES})
target_link_libraries(simhuman-bench PRIVATE simhuman::components simhuman::ecs simhuman::systems simhuman::crowd simhuman::io simhuman::simulation simhuman::render benchmark::benchmark)
# The whole-step benchmark loads the shipped bodies and postures.
target_compile_definitions(simhuman-bench PRIVATE SIMHUMAN_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
simhuman_warnings(simhuman-bench)

# simhuman-bench must keep Google Benchmark's output flags (--benchmark_format=json,
# --benchmark_out): run one fast benchmark briefly and check its JSON.
if(SIMHUMAN_BUILD_TESTS)
  add_test(NAME Bench.JsonOutput
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:simhuman-bench> "-DFILTER=^BM_Physics_Balls/1000$"
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/json-check -P ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_output.cmake)
  set_tests_properties(Bench.JsonOutput PROPERTIES TIMEOUT 300 LABELS bench)
endif()
