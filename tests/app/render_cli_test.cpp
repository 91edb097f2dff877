// `simhuman render` of a model file with --posture: a .wrl gets its joints from the
// .dat beside it; a .wrl alone has none, and the error says to load the .dat. Far
// humans of the shipped bodies are drawn with their reduced meshes, and --follow
// puts the Trace camera on a chosen human.
// Renders headlessly through EGL (Mesa llvmpipe on machines without a GPU).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "run_simhuman.hpp"

namespace {
namespace fs = std::filesystem;
using simhuman::testing_cli::run_simhuman;

const fs::path kData = SIMHUMAN_SOURCE_DIR "/data";

std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}
}  // namespace

TEST(RenderCommand, WrlWithItsDatBesideItTakesThePosture) {
  const fs::path png = fs::temp_directory_path() / ("simhuman-render-wrl-" + std::to_string(::getpid()) + ".png");
  const auto [rc, text] = run_simhuman("render " + q(kData / "man.wrl") + " --posture " + q(kData / "bend.pos") +
                                       " -o " + q(png) + " --width 64 --height 48");
  EXPECT_EQ(rc, 0) << text;
  EXPECT_TRUE(fs::exists(png));
  fs::remove(png);
}

TEST(RenderCommand, WrlAloneWithAPostureSaysToLoadTheDat) {
  const fs::path dir = fs::temp_directory_path() / ("simhuman-render-wrl-alone-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::copy_file(kData / "man.wrl", dir / "man.wrl", fs::copy_options::overwrite_existing);
  const auto [rc, text] = run_simhuman("render " + q(dir / "man.wrl") + " --posture " + q(kData / "bend.pos") + " -o " +
                                       q(dir / "x.png") + " --width 64 --height 48");
  EXPECT_EQ(rc, 1) << text;
  EXPECT_NE(text.find("bend.pos:"), std::string::npos) << text;
  EXPECT_NE(text.find("has no joints"), std::string::npos) << text;
  EXPECT_NE(text.find(".dat"), std::string::npos) << text;
  // Without a posture the plain meshes still render.
  const auto [rc2, text2] = run_simhuman("render " + q(dir / "man.wrl") + " -o " + q(dir / "y.png") +
                                         " --width 64 --height 48");
  EXPECT_EQ(rc2, 0) << text2;
  fs::remove_all(dir);
}

TEST(RenderCommand, FarHumansGetTheReducedMeshAndFollowPicksWhoTheCameraTraces) {
  const fs::path dir = fs::temp_directory_path() / ("simhuman-render-lod-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    // Three men 0, 20 and 40 m along -z, the camera 6.5 m behind the first.
    std::ofstream f(dir / "line.json");
    f << R"({ "room": { "half_x": 4, "half_z": 45 }, "humans": [)";
    for (int i = 0; i < 3; ++i)
      f << (i ? "," : "") << R"({ "model": ")" << (kData / "man.dat").string() << R"(", "position": [0, 0, )" << -20 * i
        << "] }";
    f << R"(], "camera": { "target": [0, 1, 0], "distance": 6.5, "yaw": 0, "pitch": 0.1 } })";
  }
  const fs::path png = dir / "x.png";
  const auto [rc, text] = run_simhuman("render " + q(dir / "line.json") + " -o " + q(png) + " --width 160 --height 90");
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("drawn 3 (full mesh 1, reduced 2)"), std::string::npos) << text;
  const auto [rc2, text2] = run_simhuman("render " + q(dir / "line.json") + " -o " + q(png) +
                                         " --width 160 --height 90 --lod-distance 0");
  EXPECT_EQ(rc2, 0) << text2;
  EXPECT_NE(text2.find("drawn 3 (full mesh 3, reduced 0)"), std::string::npos) << text2;
  // Following the middle one: the Trace camera is 6.5 m behind it, so it is drawn
  // in full, the last one 26.5 m ahead reduced, and the first, behind the camera, culled.
  const auto [rc3, text3] = run_simhuman("render " + q(dir / "line.json") + " -o " + q(png) +
                                         " --width 160 --height 90 --follow 1");
  EXPECT_EQ(rc3, 0) << text3;
  EXPECT_NE(text3.find("trace camera"), std::string::npos) << text3;
  EXPECT_NE(text3.find("drawn 2 (full mesh 1, reduced 1), culled 1"), std::string::npos) << text3;
  // 30 m behind it instead: all three ahead, the first within 12 m.
  const auto [rc5, text5] = run_simhuman("render " + q(dir / "line.json") + " -o " + q(png) +
                                         " --width 160 --height 90 --follow 1 --distance 30");
  EXPECT_EQ(rc5, 0) << text5;
  EXPECT_NE(text5.find("drawn 3 (full mesh 1, reduced 2), culled 0"), std::string::npos) << text5;
  const auto [rc4, text4] = run_simhuman("render " + q(dir / "line.json") + " -o " + q(png) + " --follow 3");
  EXPECT_EQ(rc4, 1) << text4;
  EXPECT_NE(text4.find("--follow 3: the scene has 3 humans"), std::string::npos) << text4;
  fs::remove_all(dir);
}
