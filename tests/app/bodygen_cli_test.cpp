// `simhuman bodygen`: writes a loadable body (.wrl + .dat) and postures; bad flags
// are usage errors.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "run_simhuman.hpp"

namespace {
namespace fs = std::filesystem;
using simhuman::testing_cli::run_simhuman;
}  // namespace

TEST(BodygenCommand, WritesABodyThatInfoLoads) {
  const fs::path dir = fs::temp_directory_path() / ("simhuman-bodygen-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto [rc, text] = run_simhuman("bodygen --sex female --height 1.62 --bmi 21 --seed 7 --lod reduced --out " +
                                       (dir / "ann").string() + " --postures " + (dir / "pos").string());
  ASSERT_EQ(rc, 0) << text;
  EXPECT_TRUE(fs::exists(dir / "ann.wrl"));
  EXPECT_TRUE(fs::exists(dir / "pos" / "walk1.pos"));
  const auto [rc2, json_text] = run_simhuman("info --json " + (dir / "ann.dat").string());
  ASSERT_EQ(rc2, 0) << json_text;
  const auto j = nlohmann::json::parse(json_text.substr(json_text.find('{')));
  EXPECT_EQ(j["segments"].size(), 19u);
  EXPECT_EQ(j["joints"].size(), 19u);
  double top = 0;
  for (const auto& s : j["segments"]) top = std::max(top, s["bbox_max"][1].get<double>());
  EXPECT_NEAR(top, 1.62, 0.02) << "the body is as tall as asked";
  fs::remove_all(dir);
}

TEST(BodygenCommand, BadValuesAreUsageErrors) {
  EXPECT_EQ(run_simhuman("bodygen --sex robot --out /tmp/x").first, 2);
  EXPECT_EQ(run_simhuman("bodygen --height 9 --out /tmp/x").first, 2);
  EXPECT_EQ(run_simhuman("bodygen --bmi nan --out /tmp/x").first, 2);
}
