// The simhuman command line, run as a child process: help, version, exit codes for
// usage errors and failures, subcommand discovery and the bench pass-through.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;  // exit status, or 128 + signal
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "simhuman-app-test-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Runs program with args (no shell), stdout and stderr captured through files.
Result run(const std::string& program, const std::vector<std::string>& args) {
  TempDir dir;
  const fs::path out = dir.path() / "stdout";
  const fs::path err = dir.path() / "stderr";
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int n = ::open("/dev/null", O_RDONLY);
    if (o < 0 || e < 0 || n < 0) ::_exit(126);
    ::dup2(n, 0);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(program.c_str()));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(program.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
  }
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

Result simhuman(const std::vector<std::string>& args) { return run(SIMHUMAN_EXE, args); }

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// Subcommand names as listed under "SUBCOMMANDS:" in the help text.
std::vector<std::string> listed_subcommands(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool in_list = false;
  while (std::getline(in, line)) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (!in_list) continue;
    if (line.empty() || line[0] != ' ') break;
    std::istringstream words(line);
    std::string name;
    words >> name;
    names.push_back(name);
  }
  return names;
}

TEST(Cli, HelpListsSubcommandsAndExitsZero) {
  const Result r = simhuman({"--help"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "version")) << r.out;
  EXPECT_TRUE(contains(r.out, "bench")) << r.out;
  const std::vector<std::string> names = listed_subcommands(r.out);
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end())) << r.out;
  EXPECT_NE(std::find(names.begin(), names.end(), "version"), names.end()) << r.out;
  EXPECT_NE(std::find(names.begin(), names.end(), "bench"), names.end()) << r.out;
}

TEST(Cli, EveryCmdFileIsASubcommand) {
  // app/cmd_<name>.cpp registers the subcommand <name>.
  const std::vector<std::string> names = listed_subcommands(simhuman({"--help"}).out);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(SIMHUMAN_SOURCE_DIR) / "app")) {
    const std::string file = entry.path().filename().string();
    if (file.rfind("cmd_", 0) != 0 || entry.path().extension() != ".cpp") continue;
    ++files;
    const std::string name = entry.path().stem().string().substr(4);
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end())
        << file << " should register the subcommand '" << name << "'";
  }
  EXPECT_GE(files, 2);
}

TEST(Cli, SubcommandHelpExitsZero) {
  const Result r = simhuman({"version", "--help"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "version")) << r.out;
}

TEST(Cli, VersionPrintsVersionCompilerAndBuildType) {
  const Result r = simhuman({"version"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind(std::string("simhuman ") + SIMHUMAN_VERSION + "\n", 0), 0u) << r.out;
  EXPECT_TRUE(contains(r.out, "compiler: ")) << r.out;
  EXPECT_TRUE(contains(r.out, "build type: ")) << r.out;
  EXPECT_EQ(r.err, "");
}

TEST(Cli, NoSubcommandIsAUsageError) {
  const Result r = simhuman({});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "subcommand is required")) << r.err;
  EXPECT_TRUE(contains(r.err, "Subcommands:")) << r.err;  // the help, on stderr
  EXPECT_EQ(r.out, "");
}

TEST(Cli, UnknownSubcommandExitsTwoWithClearMessage) {
  const Result r = simhuman({"frobnicate"});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "unknown subcommand 'frobnicate'")) << r.err;
  EXPECT_TRUE(contains(r.err, "simhuman --help")) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST(Cli, BadFlagExitsTwo) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--no-such-flag"}, std::vector<std::string>{"version", "--no-such-flag"}}) {
    const Result r = simhuman(args);
    EXPECT_EQ(r.code, 2) << args.back();
    EXPECT_TRUE(contains(r.err, "--no-such-flag")) << r.err;
    EXPECT_EQ(r.out, "");
  }
}

TEST(Cli, ExtraArgumentToSubcommandExitsTwo) {
  const Result r = simhuman({"version", "extra"});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "extra")) << r.err;
  EXPECT_TRUE(contains(r.err, "simhuman version --help")) << r.err;
}

// A copy of simhuman in a fresh app/ directory, so bench finds what we put beside it.
class CliBench : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_.path() / "app");
    exe_ = dir_.path() / "app" / "simhuman";
    fs::copy_file(SIMHUMAN_EXE, exe_);
  }
  void fake_bench(const fs::path& where) {
    fs::create_directories(where.parent_path());
    std::ofstream(where) << "#!/bin/sh\nfor a in \"$@\"; do echo \"arg:$a\"; done\nexit 7\n";
    fs::permissions(where, fs::perms::owner_all);
  }
  TempDir dir_;
  fs::path exe_;
};

TEST_F(CliBench, MissingBinaryIsAFailure) {
  const Result r = run(exe_.string(), {"bench"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("simhuman: error: cannot find simhuman-bench", 0), 0u) << r.err;
}

TEST_F(CliBench, PassesArgumentsAndExitStatusThrough) {
  fake_bench(dir_.path() / "bench" / "simhuman-bench");  // the build-tree layout
  const Result r = run(exe_.string(), {"bench", "--benchmark_filter=BM_Ecs", "x y"});
  EXPECT_EQ(r.code, 7) << r.err;
  EXPECT_EQ(r.out, "arg:--benchmark_filter=BM_Ecs\narg:x y\n");
}

TEST_F(CliBench, PrefersBinaryNextToExecutableAndPassesHelpThrough) {
  fake_bench(dir_.path() / "app" / "simhuman-bench");
  fake_bench(dir_.path() / "bench" / "simhuman-bench");
  std::ofstream(dir_.path() / "bench" / "simhuman-bench") << "#!/bin/sh\nexit 9\n";
  const Result r = run(exe_.string(), {"bench", "--help", "-h", "version", "--x=1"});
  EXPECT_EQ(r.code, 7) << r.err;
  EXPECT_EQ(r.out, "arg:--help\narg:-h\narg:version\narg:--x=1\n");
}

}  // namespace
