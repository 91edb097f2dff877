# libFuzzer targets (configure with CC=clang CXX=clang++ -DSIMHUMAN_BUILD_FUZZ=ON;
# `make fuzz` does that in build-fuzz/ and runs each target for FUZZ_SECONDS).
#
# Every fuzz/<name>_fuzz.cpp is one target, linking simhuman::io and ::crowd, that defines
#   extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
# Other targets can call simhuman_fuzz(NAME <name> SOURCES ... DEPS ...) directly.
# Inputs found are kept in fuzz/corpus-<name>/ (ignored by git); a committed seed
# corpus, if any, lives in fuzz/seeds/<name>/. The list of targets is written to
# <build>/fuzz/fuzz_targets.txt ("<name> <path>" per line) for scripts/fuzz.sh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SIMHUMAN_BUILD_FUZZ needs clang: configure with CC=clang CXX=clang++ "
                      "(found ${CMAKE_CXX_COMPILER_ID})")
endif()

set(SIMHUMAN_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                        -fno-omit-frame-pointer -g)
# The libraries get coverage and sanitizer instrumentation too (without libFuzzer's
# main), so the fuzzer is guided by the code under test, not only by the harness.
get_property(_simhuman_libs GLOBAL PROPERTY SIMHUMAN_LIBRARIES)
foreach(lib IN LISTS _simhuman_libs)
  get_target_property(_type ${lib} TYPE)
  if(NOT _type STREQUAL "INTERFACE_LIBRARY")
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                                          -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  endif()
endforeach()

add_custom_target(simhuman_fuzz_targets)
set_property(GLOBAL PROPERTY SIMHUMAN_FUZZ_TARGETS "")

# simhuman_fuzz(NAME <name> SOURCES ... [DEPS ...]) -> executable <name>_fuzz
function(simhuman_fuzz)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  if(NOT A_NAME OR NOT A_SOURCES)
    message(FATAL_ERROR "simhuman_fuzz: NAME and SOURCES are required")
  endif()
  set(t ${A_NAME}_fuzz)
  add_executable(${t} ${A_SOURCES})
  target_link_libraries(${t} PRIVATE ${A_DEPS})
  target_compile_options(${t} PRIVATE ${SIMHUMAN_FUZZ_FLAGS})
  target_link_options(${t} PRIVATE ${SIMHUMAN_FUZZ_FLAGS})
  simhuman_warnings(${t})
  add_dependencies(simhuman_fuzz_targets ${t})
  set_property(GLOBAL APPEND PROPERTY SIMHUMAN_FUZZ_TARGETS ${A_NAME})
endfunction()

file(GLOB _fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
list(SORT _fuzz_sources)
foreach(src IN LISTS _fuzz_sources)
  get_filename_component(_stem ${src} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" _name ${_stem})
  simhuman_fuzz(NAME ${_name} SOURCES ${src} DEPS simhuman::io simhuman::crowd)
endforeach()

# Written at generate time, after every simhuman_fuzz call in this directory.
get_property(_targets GLOBAL PROPERTY SIMHUMAN_FUZZ_TARGETS)
set(_lines "")
foreach(name IN LISTS _targets)
  string(APPEND _lines "${name} $<TARGET_FILE:${name}_fuzz>\n")
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.txt CONTENT "${_lines}")
list(LENGTH _targets _count)
message(STATUS "simhuman: ${_count} fuzz target(s): ${_targets}")
