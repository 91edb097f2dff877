# simhuman::io — file formats and asset production: text scanning with located
# errors, VRML97 / H-Anim, the joint hierarchy file, postures, scenes (JSON, with
# nlohmann-json), body generation. Every *.cpp here belongs to the library.
find_package(nlohmann_json 3 REQUIRED)
file(GLOB SIMHUMAN_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
simhuman_library(NAME io SOURCES ${SIMHUMAN_IO_SOURCES} DEPS simhuman::components)
target_link_libraries(simhuman_io PRIVATE nlohmann_json::nlohmann_json)
