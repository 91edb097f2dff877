// `simhuman version`: the project version, the compiler and the build type, which
// app/CMakeLists.txt passes in as compile definitions.
#include <iostream>
#include <string_view>

#include "app/command.hpp"

#ifndef SIMHUMAN_VERSION
#error "SIMHUMAN_VERSION must be defined by the build"
#endif
#ifndef SIMHUMAN_COMPILER
#define SIMHUMAN_COMPILER "unknown"
#endif
#ifndef SIMHUMAN_BUILD_TYPE
#define SIMHUMAN_BUILD_TYPE ""
#endif

namespace {

void setup(CLI::App& root) {
  CLI::App* cmd = root.add_subcommand("version", "Print the simhuman version, compiler and build type");
  cmd->callback([] {
    constexpr std::string_view build_type = SIMHUMAN_BUILD_TYPE;
    std::cout << "simhuman " << SIMHUMAN_VERSION << '\n'
              << "compiler: " << SIMHUMAN_COMPILER << '\n'
              << "build type: " << (build_type.empty() ? std::string_view("(none)") : build_type) << '\n';
  });
}

const simhuman::app::RegisterCommand registered{"version", setup};

}  // namespace
