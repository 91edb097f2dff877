# The GoogleTest suite. tests/ mirrors the source tree: ecs/world.hpp is tested by
# tests/ecs/world_test.cpp. One test executable per library directory.
find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that start threads carry the ctest label "threads" (`make test-tsan` runs
# `ctest -L threads` under ThreadSanitizer). They are found in the sources, so a new
# test needs no list. A TEST / TEST_F / TEST_P uses threads when its text (from its
# macro to the next test's) matches SIMHUMAN_THREADS_PARALLEL (a parallel API, a
# thread count other than a literal 1, `// uses threads`), or mentions a Scheduler or
# ThreadPool without saying it has one thread (SIMHUMAN_THREADS_ONE; the defaults
# take every core). The same test on the text above a file's first test (fixtures,
# helpers) labels every test of the file. A helper that starts threads defined
# between tests: put `// uses threads` in the tests that call it.
set(SIMHUMAN_THREADS_PARALLEL
    "par_each|parallel_for|std::j?thread|std::async|threads ?= ?([02-9]|1[0-9]|[A-Za-z_])|ThreadPool [A-Za-z_]+[({]([^1)}]|1[0-9])|// uses threads")
set(SIMHUMAN_THREADS_POOL "Scheduler|ThreadPool")
set(SIMHUMAN_THREADS_ONE "threads ?= ?1[^0-9]|ThreadPool [A-Za-z_]+[({]1[)}]")

function(simhuman_text_uses_threads out text)
  set(uses FALSE)
  if(text MATCHES "${SIMHUMAN_THREADS_PARALLEL}")
    set(uses TRUE)
  elseif(text MATCHES "${SIMHUMAN_THREADS_POOL}" AND NOT text MATCHES "${SIMHUMAN_THREADS_ONE}")
    set(uses TRUE)
  endif()
  set(${out} ${uses} PARENT_SCOPE)
endfunction()

# simhuman_thread_tests(<out-var> <source>...): gtest filter patterns of the tests in
# the sources that use threads (see above); empty when none does.
function(simhuman_thread_tests out)
  set(patterns "")
  set(head_re "(^|[^A-Za-z0-9_])(TEST|TEST_F|TEST_P|TYPED_TEST)\\([ \t\r\n]*[A-Za-z0-9_]+[ \t\r\n]*,[ \t\r\n]*[A-Za-z0-9_]+")
  foreach(src IN LISTS ARGN)
    get_filename_component(src "${src}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    if(NOT src MATCHES "_test\\.cpp$")
      continue()
    endif()
    file(READ "${src}" text)
    string(REGEX MATCHALL "${head_re}" heads "${text}")
    if(NOT heads)
      continue()
    endif()
    list(GET heads 0 first)
    string(FIND "${text}" "${first}" start)
    string(SUBSTRING "${text}" 0 ${start} preamble)
    simhuman_text_uses_threads(whole_file "${preamble}")
    list(LENGTH heads n)
    math(EXPR last "${n} - 1")
    foreach(i RANGE ${last})
      list(GET heads ${i} head)
      string(FIND "${text}" "${head}" from)
      if(i LESS last)
        math(EXPR j "${i} + 1")
        list(GET heads ${j} next)
        string(FIND "${text}" "${next}" to)
        math(EXPR len "${to} - ${from}")
      else()
        set(len -1)
      endif()
      string(SUBSTRING "${text}" ${from} ${len} chunk)
      simhuman_text_uses_threads(uses "${chunk}")
      if(whole_file OR uses)
        string(REGEX REPLACE "^[^A-Za-z0-9_]?([A-Z_]+)\\([ \t\r\n]*([A-Za-z0-9_]+)[ \t\r\n]*,[ \t\r\n]*([A-Za-z0-9_]+)$"
                             "\\1;\\2;\\3" parts "${head}")
        list(GET parts 0 macro)
        list(GET parts 1 suite)
        list(GET parts 2 name)
        if(macro STREQUAL "TEST_P")
          list(APPEND patterns "*/${suite}.${name}/*")
        elseif(macro STREQUAL "TYPED_TEST")
          list(APPEND patterns "${suite}/*.${name}")
        else()
          list(APPEND patterns "${suite}.${name}")
        endif()
      endif()
    endforeach()
  endforeach()
  set(${out} "${patterns}" PARENT_SCOPE)
endfunction()

# Builds every test executable that holds a test labelled "threads" (what
# `make test-tsan` needs; it does not build the rest).
add_custom_target(simhuman_threads_tests)

# simhuman_test(NAME <exe> SOURCES ... DEPS ...)
function(simhuman_test)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${A_NAME} PRIVATE SIMHUMAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               SIMHUMAN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  simhuman_warnings(${A_NAME})
  simhuman_thread_tests(threaded ${A_SOURCES})
  if(threaded)
    list(JOIN threaded ":" filter)
    gtest_discover_tests(${A_NAME} DISCOVERY_TIMEOUT 60 TEST_FILTER "${filter}"
                         PROPERTIES TIMEOUT 300 LABELS threads)
    gtest_discover_tests(${A_NAME} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${filter}" PROPERTIES TIMEOUT 300)
    add_dependencies(simhuman_threads_tests ${A_NAME})
  else()
    gtest_discover_tests(${A_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

add_subdirectory(ecs)
add_subdirectory(components)
add_subdirectory(systems)
add_subdirectory(io)
add_subdirectory(app)
add_subdirectory(install)
add_subdirectory(docs)
add_subdirectory(mpi)
