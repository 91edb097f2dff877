# simhuman: a C++20 entity-component-system framework for real-time simulated humans.
# Top-level build: options, shared warning flags, the libraries (ecs, components,
# systems, io, render, simulation), the app, tests, benchmarks and the installable
# CMake package.
cmake_minimum_required(VERSION 3.25)
project(simhuman VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SIMHUMAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SIMHUMAN_TSAN "Build with ThreadSanitizer" OFF)
option(SIMHUMAN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SIMHUMAN_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(SIMHUMAN_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

if(SIMHUMAN_SANITIZE AND SIMHUMAN_TSAN)
  message(FATAL_ERROR "SIMHUMAN_SANITIZE and SIMHUMAN_TSAN cannot be combined")
endif()
if(SIMHUMAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SIMHUMAN_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # scenes, `info --json` (Debian: nlohmann-json3-dev)

include(cmake/SimhumanTarget.cmake)
include(cmake/SimhumanDependencies.cmake)
simhuman_find_epoxy(REQUIRED)  # simhuman::render (Debian: libepoxy-dev, pkgconf)

add_subdirectory(ecs)
add_subdirectory(components)
add_subdirectory(io)
add_subdirectory(systems)
add_subdirectory(app)

if(SIMHUMAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SIMHUMAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SIMHUMAN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

include(cmake/Install.cmake)
