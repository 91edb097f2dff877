// Runs the built simhuman executable (SIMHUMAN_EXE) through the shell for the
// command-line tests: returns the exit status and stdout and stderr together.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

namespace simhuman::testing_cli {

inline std::pair<int, std::string> run_simhuman(const std::string& args) {
  static int call = 0;
  const auto out = std::filesystem::temp_directory_path() /
                   ("simhuman-cli-" + std::to_string(::getpid()) + "-" + std::to_string(call++) + ".txt");
  const int rc = std::system((std::string(SIMHUMAN_EXE) + " " + args + " > " + out.string() + " 2>&1").c_str());
  std::ifstream in(out);
  std::stringstream s;
  s << in.rdbuf();
  std::filesystem::remove(out);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, s.str()};
}

}  // namespace simhuman::testing_cli
