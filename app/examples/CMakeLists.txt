# Example programs that embed simhuman through the facade (app/sim/simulation.hpp). The
# test suite builds and runs each one (tests/app/CMakeLists.txt).
add_executable(hello_human hello_human.cpp)
target_link_libraries(hello_human PRIVATE simhuman::simulation)
target_compile_definitions(hello_human PRIVATE SIMHUMAN_EXAMPLE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
simhuman_warnings(hello_human)

# A new simulation composed from the plugins plus a system of its own (greeting).
add_executable(greeting greeting.cpp)
target_link_libraries(greeting PRIVATE simhuman::simulation)
target_compile_definitions(greeting PRIVATE SIMHUMAN_EXAMPLE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
simhuman_warnings(greeting)
