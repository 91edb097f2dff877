// simhuman: the command-line entry point. Subcommands register themselves from
// app/cmd_<name>.cpp (see app/command.hpp); this file only builds the CLI11 tree,
// parses, and maps outcomes to exit codes:
//   0  success (including --help)
//   1  a subcommand failed (it threw a std::exception): "simhuman: error: <what>"
//   2  usage error (unknown subcommand or flag, missing or bad value, no subcommand)
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "app/command.hpp"

namespace simhuman::app {
namespace {

struct Registration {
  std::string name;
  CommandSetup setup;
};

// A function-local static, so registrations from other translation units work
// whatever the static-initialisation order.
std::vector<Registration>& registry() {
  static std::vector<Registration> commands;
  return commands;
}

constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// The most specific (sub)command that was being parsed, for "Run '... --help'".
const CLI::App* innermost(const CLI::App& app) {
  const CLI::App* at = &app;
  for (;;) {
    const CLI::App* next = nullptr;
    for (const CLI::App* s : at->get_subcommands()) next = s;  // the ones actually parsed
    if (!next) return at;
    at = next;
  }
}

std::string command_path(const CLI::App* app) {
  std::string path;
  for (const CLI::App* a = app; a; a = a->get_parent())
    path = path.empty() ? a->get_name() : std::string(a->get_name()).append(" ").append(path);
  return path;
}

std::size_t defined_count(CLI::App& app) {
  return app.get_subcommands([](CLI::App*) { return true; }).size();
}

int run(int argc, char** argv) {
  CLI::App root{"simhuman: a C++20 entity-component-system framework for real-time simulated humans.", "simhuman"};
  root.require_subcommand(1);

  // Build the tree, subcommands sorted by name so --help lists them stably.
  std::vector<Registration> commands = registry();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  for (std::size_t i = 0; i < commands.size(); ++i) {
    const auto& c = commands[i];
    if (i > 0 && commands[i - 1].name == c.name) {
      std::cerr << "simhuman: internal error: subcommand '" << c.name << "' is registered twice\n";
      return kExitFailure;
    }
    const std::size_t before = defined_count(root);
    try {
      c.setup(root);
      root.get_subcommand(c.name);  // throws if setup did not add it under that name
    } catch (const std::exception& e) {
      std::cerr << "simhuman: internal error: setting up subcommand '" << c.name << "': " << e.what() << '\n';
      return kExitFailure;
    }
    if (defined_count(root) != before + 1) {
      std::cerr << "simhuman: internal error: setup of '" << c.name << "' must add exactly one subcommand\n";
      return kExitFailure;
    }
  }

  // Set after the subcommands exist, which would otherwise inherit it.
  root.footer("Run 'simhuman <subcommand> --help' for the options of a subcommand.");

  try {
    root.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a subcommand chose its exit status and printed its own output
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      return root.exit(e);  // --help (or --help-all): prints help to stdout, exit 0
    }
    const CLI::App* where = innermost(root);
    std::string message = e.what();
    if (where == &root && root.get_subcommands().empty()) {
      // Nothing selected: an unknown subcommand or option, or nothing at all.
      const std::vector<std::string> extra = root.remaining();
      if (!extra.empty() && !extra.front().empty()) {
        const bool option = extra.front()[0] == '-';
        message = std::string(option ? "unknown option '" : "unknown subcommand '") + extra.front() + "'";
      } else {
        message = "a subcommand is required";
        std::cerr << root.help() << '\n';
      }
    }
    std::cerr << "simhuman: " << message << "\n"
              << "Run '" << command_path(where) << " --help' for more information.\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cout.flush();
    std::cerr << "simhuman: error: " << e.what() << '\n';
    return kExitFailure;
  } catch (...) {
    std::cout.flush();
    std::cerr << "simhuman: error: unknown exception\n";
    return kExitFailure;
  }
  return 0;
}

}  // namespace

RegisterCommand::RegisterCommand(const char* name, CommandSetup setup) { registry().push_back({name, setup}); }

}  // namespace simhuman::app

int main(int argc, char** argv) {
  // run() reports every failure itself; this only keeps an exception thrown while
  // reporting one (a failing stream) from escaping main.
  try {
    return simhuman::app::run(argc, argv);
  } catch (...) {
    return 1;
  }
}
