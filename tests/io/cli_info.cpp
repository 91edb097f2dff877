// `simhuman info`, run as a child process on the io test data: text and JSON
// output, warnings on stderr, and exit codes for bad models and usage errors.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io_test_util.hpp"

namespace {

using simhuman::io::test::data_path;
using simhuman::io::test::TempDir;

struct Result {
  int code = -1;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Result run(const std::vector<std::string>& args) {
  TempDir dir;
  auto out = dir / "stdout", err = dir / "stderr";
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (o < 0 || e < 0) ::_exit(126);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv;
    std::string exe = SIMHUMAN_EXE;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(InfoCommand, TextForJointFile) {
  Result r = run({"info", data_path("man.dat").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* part :
       {"model man (", "mesh file: man.wrl", "7 segments, 56 vertices, 84 faces, 7 joints",
        "____ Hip ____\nVertices : 8\nColours : 2\nFaces : 12\n"
        "Bounding box : (-0.07, 0.36, -0.05) -> (0.07, 0.44, 0.05)\n",
        "____ Left_Shin ____", "Joint tree (7 joints", "\n  Hip  centre (0, 0.4, 0)  min (0, 0, 0)  max (0, 0, 0)\n",
        "\n    Abdomen  centre (0, 0.4, 0)  min (-1.45, -0.6, -0.5)  max (0.45, 0.6, 0.5)\n", "\n      Chest  centre",
        "\n      Left_Shin  centre (0.037, 0.2, 0.01)"})
    EXPECT_TRUE(contains(r.out, part)) << part << "\n--- got:\n" << r.out;
  EXPECT_TRUE(contains(r.err, "man.dat:15:5: warning: END name 'Adbomen'")) << r.err;
}

TEST(InfoCommand, JsonForJointFile) {
  Result r = run({"info", "--json", data_path("man.dat").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "man");
  EXPECT_EQ(j["mesh_file"], "man.wrl");
  ASSERT_EQ(j["segments"].size(), 7u);
  const auto& hip = j["segments"][0];
  EXPECT_EQ(hip["name"], "Hip");
  EXPECT_EQ(hip["vertices"], 8);
  EXPECT_EQ(hip["faces"], 12);
  EXPECT_EQ(hip["colours"], 2);
  EXPECT_EQ(hip["bbox_min"], nlohmann::json({-0.07, 0.36, -0.05}));
  EXPECT_EQ(hip["bbox_max"], nlohmann::json({0.07, 0.44, 0.05}));
  ASSERT_EQ(j["joints"].size(), 7u);
  EXPECT_TRUE(j["joints"][0]["parent"].is_null());
  EXPECT_EQ(j["joints"][1]["name"], "Abdomen");
  EXPECT_EQ(j["joints"][1]["parent"], "Hip");
  EXPECT_EQ(j["joints"][1]["mesh"], "Abdomen");
  EXPECT_EQ(j["joints"][1]["min"], nlohmann::json({-1.45, -0.6, -0.5}));
  EXPECT_EQ(j["joints"][4]["parent"], "Right_Thigh");
  EXPECT_EQ(j["joints"][6]["centre"], nlohmann::json({0.037, 0.2, 0.01}));
  ASSERT_EQ(j["warnings"].size(), 1u);
}

TEST(InfoCommand, JsonForHAnimFile) {
  Result r = run({"info", data_path("hanim_boy.wrl").string(), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "boy");
  ASSERT_EQ(j["joints"].size(), 5u);
  EXPECT_EQ(j["joints"][2]["name"], "l_thigh");
  EXPECT_EQ(j["joints"][2]["parent"], "pelvis");
  ASSERT_EQ(j["segments"].size(), 5u);
  EXPECT_EQ(j["segments"][0]["name"], "HumanoidRoot");
  EXPECT_TRUE(j["segments"][0]["bbox_min"].is_null());
  EXPECT_EQ(j["segments"][1]["vertices"], 4);
  EXPECT_TRUE(j["warnings"].empty());
}

TEST(InfoCommand, PlainVrmlHasNoJoints) {
  Result r = run({"info", data_path("left_thigh.wrl").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "____ Left_Thigh ____\nVertices : 11\nColours : 5\nFaces : 9\n")) << r.out;
  EXPECT_TRUE(contains(r.out, "Joint tree (0 joints")) << r.out;
}

TEST(InfoCommand, Failures) {
  TempDir dir;
  Result missing = run({"info", (dir / "none.dat").string()});
  EXPECT_EQ(missing.code, 1);
  EXPECT_TRUE(contains(missing.err, "simhuman: error: cannot open")) << missing.err;

  std::ofstream(dir / "bad.wrl")
      << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n coord Coordinate { point [ 0 0 0 ] }\n"
         " coordIndex [ 0 7 0 ] } }\n";
  Result bad = run({"info", (dir / "bad.wrl").string()});
  EXPECT_EQ(bad.code, 1);
  EXPECT_TRUE(contains(bad.err, "bad.wrl:4:17: expected a point index below 1")) << bad.err;

  std::ofstream(dir / "model.obj") << "v 0 0 0\n";
  Result obj = run({"info", (dir / "model.obj").string()});
  EXPECT_EQ(obj.code, 1);
  EXPECT_TRUE(contains(obj.err, "expected a .dat")) << obj.err;

  EXPECT_EQ(run({"info"}).code, 2);  // MODEL is required
}

}  // namespace
