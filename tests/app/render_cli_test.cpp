// `simhuman render` of a model file with --posture: a .wrl gets its joints from the
// .dat beside it; a .wrl alone has none, and the error says to load the .dat.
// Renders headlessly through EGL (Mesa llvmpipe on machines without a GPU).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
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
