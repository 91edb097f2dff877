# The simhuman command-line program: main.cpp plus one cmd_<name>.cpp per subcommand.
# Each cmd_<name>.cpp registers itself (see command.hpp), so adding a subcommand is
# adding a file; the glob picks it up at the next build.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # `simhuman info --json` (Debian: nlohmann-json3-dev)
include(GNUInstallDirs)
# simhuman::simulation — the embedding facade (sim/simulation.hpp) and the scene-to-world
# builder: a library, so app/examples and other programs link it like the others.
simhuman_library(NAME simulation SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/sim/simulation.cpp ${CMAKE_CURRENT_SOURCE_DIR}/sim/scene_world.cpp
                 DEPS simhuman::systems simhuman::io)
file(GLOB SIMHUMAN_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(simhuman ${SIMHUMAN_APP_SOURCES})
target_link_libraries(simhuman PRIVATE simhuman::simulation simhuman::crowd simhuman::systems simhuman::io simhuman::render CLI11::CLI11 nlohmann_json::nlohmann_json)
# `simhuman view`: a GLFW window with Dear ImGui (Debian libglfw3-dev, libimgui-dev
# 1.86 with its GLFW and OpenGL3 back ends built in, which needs libstb).
find_package(glfw3 REQUIRED)
find_path(SIMHUMAN_IMGUI_INCLUDE imgui.h PATH_SUFFIXES imgui REQUIRED)
find_library(SIMHUMAN_IMGUI_LIBRARY imgui REQUIRED)
target_include_directories(simhuman SYSTEM PRIVATE ${SIMHUMAN_IMGUI_INCLUDE} ${SIMHUMAN_IMGUI_INCLUDE}/backends)
target_link_libraries(simhuman PRIVATE glfw ${SIMHUMAN_IMGUI_LIBRARY} stb epoxy ${CMAKE_DL_LIBS})
# `mpirun -np N simhuman crowd SCENE`: the crowd over N processes (systems/crowd/mpi/).
if(SIMHUMAN_WITH_MPI)
  target_link_libraries(simhuman PRIVATE simhuman::crowd_mpi)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/cmd_crowd.cpp APPEND PROPERTY COMPILE_DEFINITIONS SIMHUMAN_WITH_MPI=1)
endif()
# The app includes "app/command.hpp" like the libraries' "ecs/world.hpp".
target_include_directories(simhuman PRIVATE ${PROJECT_SOURCE_DIR})
simhuman_warnings(simhuman)

# What `simhuman version` prints (only cmd_version.cpp sees these).
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/cmd_version.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  SIMHUMAN_VERSION="${PROJECT_VERSION}"
  SIMHUMAN_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  SIMHUMAN_BUILD_TYPE="$<CONFIG>")

# Where `simhuman render` and `simhuman view` find the shipped scenes (render_scene.cpp).
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/render_scene.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  SIMHUMAN_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

install(TARGETS simhuman RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(FILES sim/simulation.hpp sim/scene_world.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/simhuman/app/sim)

# Programs embedding simhuman through the facade; the tests run them.
add_subdirectory(examples)
