# The simhuman command-line program.
find_package(CLI11 REQUIRED)
add_executable(simhuman main.cpp)
target_link_libraries(simhuman PRIVATE simhuman::systems simhuman::io CLI11::CLI11)
simhuman_warnings(simhuman)
install(TARGETS simhuman RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
