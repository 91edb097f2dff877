# Google Benchmark suite: one binary, simhuman-bench; `make bench` prints the figures.
find_package(benchmark REQUIRED)
add_executable(simhuman-bench main.cpp ecs_bench.cpp skeleton_bench.cpp)
target_link_libraries(simhuman-bench PRIVATE simhuman::components simhuman::ecs simhuman::systems simhuman::io benchmark::benchmark)
simhuman_warnings(simhuman-bench)
