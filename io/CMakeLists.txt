# simhuman::io — file formats and asset production: text scanning with located
# errors, VRML97 / H-Anim, the joint hierarchy file, postures, body generation.
file(GLOB SIMHUMAN_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(SIMHUMAN_IO_SOURCES)
  simhuman_library(NAME io SOURCES ${SIMHUMAN_IO_SOURCES} DEPS simhuman::components)
else()
  simhuman_library(NAME io DEPS simhuman::components)
endif()
