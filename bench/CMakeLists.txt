# Google Benchmark suite: one binary, simhuman-bench; `make bench` prints the figures.
find_package(benchmark REQUIRED)
file(GLOB SIMHUMAN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(simhuman-bench ${SIMHUMAN_BENCH_SOURCES})
target_link_libraries(simhuman-bench PRIVATE simhuman::components simhuman::ecs simhuman::systems simhuman::io simhuman::simulation benchmark::benchmark)
# The whole-step benchmark loads the shipped bodies and postures.
target_compile_definitions(simhuman-bench PRIVATE SIMHUMAN_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
simhuman_warnings(simhuman-bench)
