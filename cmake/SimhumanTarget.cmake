# Helpers shared by every simhuman target: the project's strict warnings and the
# include layout (sources include "ecs/world.hpp" relative to the repository root;
# installed headers live under include/simhuman/ so the same spelling works).

function(simhuman_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endfunction()

# simhuman_library(NAME <short> SOURCES ... [DEPS ...])
# Creates simhuman_<short> with alias simhuman::<short>, exported for install.
function(simhuman_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;HEADERS;DEPS" ${ARGN})
  set(t simhuman_${A_NAME})
  if(A_SOURCES)
    add_library(${t} STATIC ${A_SOURCES})
    set(scope PUBLIC)
    simhuman_warnings(${t})
  else()
    # Header-only for now.
    add_library(${t} INTERFACE)
    set(scope INTERFACE)
  endif()
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${A_NAME} OUTPUT_NAME simhuman_${A_NAME})
  target_include_directories(${t} ${scope}
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:include/simhuman>)
  target_compile_features(${t} ${scope} cxx_std_20)
  target_link_libraries(${t} ${scope} ${A_DEPS})
  add_library(simhuman::${A_NAME} ALIAS ${t})
  set_property(GLOBAL APPEND PROPERTY SIMHUMAN_LIBRARIES ${t})
endfunction()
