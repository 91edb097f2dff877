// `simhuman bench [args...]`: runs the Google Benchmark binary simhuman-bench, passing
// every argument through, e.g.
//   simhuman bench --benchmark_filter=BM_Ecs
//   simhuman bench --help          (simhuman-bench's own help)
// The binary is looked up next to this executable (/proc/self/exe), then in the build
// tree layout (<build>/app/simhuman -> <build>/bench/simhuman-bench), then under
// build/bench/ relative to the working directory. The process is replaced by
// simhuman-bench (execv), so its output and exit status are the command's.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "app/command.hpp"

namespace {

namespace fs = std::filesystem;

constexpr const char* kBenchName = "simhuman-bench";

std::vector<fs::path> candidates() {
  std::vector<fs::path> paths;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = self.parent_path();
    paths.push_back(dir / kBenchName);
    paths.push_back(dir.parent_path() / "bench" / kBenchName);
  }
  paths.push_back(fs::path("build") / "bench" / kBenchName);
  return paths;
}

bool executable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

[[noreturn]] void run_bench(std::vector<std::string> args) {
  const std::vector<fs::path> paths = candidates();
  const fs::path* found = nullptr;
  for (const fs::path& p : paths)
    if (executable(p)) {
      found = &p;
      break;
    }
  if (!found) {
    std::string looked;
    for (const fs::path& p : paths) looked += (looked.empty() ? "" : ", ") + p.string();
    throw std::runtime_error(std::string("cannot find ") + kBenchName + " (looked at " + looked +
                             "); build it with 'make bench' or "
                             "'cmake --build build --target simhuman-bench'");
  }

  const std::string program = found->string();
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  ::execv(program.c_str(), argv.data());
  throw std::system_error(errno, std::generic_category(), "cannot run " + program);
}

void setup(CLI::App& root) {
  CLI::App* cmd = root.add_subcommand("bench",
                                      "Run the benchmark suite (simhuman-bench) with these arguments; try --help");
  // Every argument after "bench" goes to simhuman-bench unparsed, in order: unknown
  // options are kept (allow_extras), the first plain word ends parsing
  // (prefix_command), and there is no CLI11 --help here, so --help reaches it too.
  cmd->allow_extras();
  cmd->prefix_command();
  cmd->set_help_flag();
  cmd->callback([cmd] { run_bench(cmd->remaining()); });
}

const simhuman::app::RegisterCommand registered{"bench", setup};

}  // namespace
