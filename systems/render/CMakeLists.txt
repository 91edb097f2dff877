# simhuman::render — the OpenGL 3.3 core renderer, headless EGL contexts, cameras,
# levels of detail by distance and PNG output. A separate library so headless users
# of simhuman::systems need no GL.
# GL entry points come from libepoxy (Debian libepoxy-dev), PNG from stb (libstb-dev).
find_path(SIMHUMAN_EPOXY_INCLUDE epoxy/gl.h REQUIRED)
find_path(SIMHUMAN_STB_INCLUDE stb/stb_image_write.h REQUIRED)
simhuman_library(NAME render
  SOURCES camera.cpp context.cpp image.cpp lod.cpp renderer.cpp render_plugin.cpp
  DEPS simhuman::systems simhuman::components simhuman::ecs)
target_include_directories(simhuman_render PRIVATE ${SIMHUMAN_EPOXY_INCLUDE} ${SIMHUMAN_STB_INCLUDE})
# libepoxy through its pkg-config imported target (cmake/SimhumanDependencies.cmake);
# the installed package config re-creates the same target for consumers.
target_link_libraries(simhuman_render PRIVATE PkgConfig::simhuman_epoxy)
