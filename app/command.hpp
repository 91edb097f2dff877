// Subcommand registration for the simhuman command-line program.
//
// Each subcommand lives in its own file app/cmd_<name>.cpp (app/CMakeLists.txt globs
// app/*.cpp, so adding the file is all it takes; main.cpp is never edited). The file
// defines a setup function and registers it at static-initialisation time:
//
//   #include "app/command.hpp"
//   namespace {
//   void setup(CLI::App& root) {
//     CLI::App* cmd = root.add_subcommand("hello", "Print a greeting");
//     auto name = std::make_shared<std::string>("world");
//     cmd->add_option("--name", *name, "Who to greet");
//     cmd->callback([name] { std::cout << "hello " << *name << '\n'; });
//   }
//   const simhuman::app::RegisterCommand registered{"hello", setup};
//   }  // namespace
//
// Rules:
//  * The setup function must add exactly one subcommand to root, named as registered
//    (main checks this); main calls the setups sorted by name, so --help is stable.
//  * Values bound with add_option must outlive the parse: capture shared state in the
//    callback (as above) or use function-local statics, never locals of setup.
//  * A callback reports failure by throwing any std::exception: main prints
//    "simhuman: error: <what>" to stderr and exits 1. Throwing a CLI::ParseError
//    (e.g. CLI::ValidationError) is a usage error: its message is printed, exit 2.
//    Throwing CLI::RuntimeError(code) exits with that code and prints nothing.
//  * Usage errors found by CLI11 (unknown subcommand, unknown flag, missing or bad
//    value) exit 2; --help exits 0.
#pragma once
#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

namespace simhuman::app {

/// A validator for floating-point options: the value must be a finite number in
/// [lo, hi]. (CLI::Range lets NaN through, since every comparison with NaN is false.)
inline CLI::Validator FiniteRange(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double v = 0;
        std::size_t used = 0;
        try {
          v = std::stod(s, &used);
        } catch (...) {
          used = 0;
        }
        if (used != s.size() || !std::isfinite(v) || v < lo || v > hi)
          return "Value " + s + " not a finite number in " + std::to_string(lo) + " to " + std::to_string(hi);
        return {};
      },
      "FLOAT in [" + std::to_string(lo) + " - " + std::to_string(hi) + "]");
}

/// Adds one subcommand (with its options and callback) to the root application.
using CommandSetup = void (*)(CLI::App& root);

/// Registers a subcommand; define one namespace-scope object per cmd_<name>.cpp.
struct RegisterCommand {
  RegisterCommand(const char* name, CommandSetup setup);
};

}  // namespace simhuman::app
