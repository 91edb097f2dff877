# simhuman::systems — the per-tick systems (functions over queries). Every *.cpp
# here belongs to the library (globbed, so parallel work never edits one list).
file(GLOB SIMHUMAN_SYSTEMS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
simhuman_library(NAME systems SOURCES ${SIMHUMAN_SYSTEMS_SOURCES} DEPS simhuman::components simhuman::ecs)
# The skeleton and skinning kernels need no errno from sqrt (so it vectorises); the AVX2 + FMA
# copy is chosen at run time (x86-64 only).
set_source_files_properties(skinning_kernels.cpp skeleton_kernels.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set_source_files_properties(skinning_kernels_avx2.cpp skeleton_kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-mavx2;-mfma;-ffp-contract=fast")
endif()

# The renderer: its own library, simhuman::render (needs OpenGL via libepoxy).
add_subdirectory(render)
add_subdirectory(crowd)
