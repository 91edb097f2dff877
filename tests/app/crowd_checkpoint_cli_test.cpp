// `simhuman crowd SCENE --checkpoint FILE` and `--resume FILE` (app/cmd_crowd.cpp,
// systems/crowd/checkpoint.hpp) as a user runs them: a run saved part-way and
// resumed prints the same people hash as one that never stopped, and bad uses
// (a cut file, another scene's file, flags that need others) are clear errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "run_simhuman.hpp"

namespace {
namespace fs = std::filesystem;
using simhuman::testing_cli::run_simhuman;

const fs::path kScenes = SIMHUMAN_SOURCE_DIR "/data/scenes";

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("simhuman-ckpt-" + std::to_string(::getpid()) + "-" + name)).string();
}

// The "people_hash" of a --json report.
std::string people_hash(const std::string& text) {
  const auto at = text.find("\"people_hash\": \"");
  return at == std::string::npos ? std::string("none") : text.substr(at + 16, 16);
}
}  // namespace

TEST(CrowdCheckpointCli, AResumedRunPrintsTheSamePeopleAsOneThatNeverStopped) {
  const std::string scene = (kScenes / "crowd" / "head_on.json").string(), ckpt = tmp("head_on.ckpt");
  const auto [rc, whole] = run_simhuman("crowd " + scene + " --seconds 6 --threads 1 --json");
  ASSERT_EQ(rc, 0) << whole;
  const auto [rc1, first] = run_simhuman("crowd " + scene + " --seconds 3 --threads 1 --json --checkpoint " + ckpt +
                                         " --checkpoint-every 1");
  ASSERT_EQ(rc1, 0) << first;
  ASSERT_TRUE(fs::exists(ckpt));
  EXPECT_FALSE(fs::exists(ckpt + ".tmp")) << "written through a temporary, then renamed";
  const auto [rc2, second] = run_simhuman("crowd " + scene + " --seconds 6 --threads 1 --json --resume " + ckpt);
  ASSERT_EQ(rc2, 0) << second;
  EXPECT_NE(people_hash(whole), "none") << whole;
  EXPECT_EQ(people_hash(second), people_hash(whole));
  EXPECT_NE(people_hash(first), people_hash(whole)) << "3 s and 6 s are different crowds";
  fs::remove(ckpt);
}

TEST(CrowdCheckpointCli, BadCheckpointsAndFlagsAreClearErrors) {
  const std::string scene = (kScenes / "crowd" / "head_on.json").string(), ckpt = tmp("bad.ckpt");
  auto [rc, text] = run_simhuman("crowd " + scene + " --seconds 1 --threads 1 --checkpoint " + ckpt);
  ASSERT_EQ(rc, 0) << text;
  // Cut short.
  const auto size = fs::file_size(ckpt);
  fs::resize_file(ckpt, size / 2);
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --seconds 2 --resume " + ckpt);
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find(ckpt), std::string::npos) << text;
  EXPECT_NE(text.find("damaged or truncated"), std::string::npos) << text;
  // Not a checkpoint at all.
  std::ofstream(ckpt, std::ios::trunc) << "{\"plan\": {}}";
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --seconds 2 --resume " + ckpt);
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("not a simhuman crowd checkpoint"), std::string::npos) << text;
  // Another scene's.
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --seconds 1 --threads 1 --checkpoint " + ckpt);
  ASSERT_EQ(rc, 0) << text;
  std::tie(rc, text) = run_simhuman("crowd " + (kScenes / "crowd" / "rimea6_corner.json").string() +
                                    " --seconds 2 --resume " + ckpt);
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("another scene"), std::string::npos) << text;
  // Flags that need others.
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --checkpoint-every 1");
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("only with --checkpoint"), std::string::npos) << text;
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --video " + tmp("x.mp4") + " --resume " + ckpt);
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("not with --checkpoint or --resume"), std::string::npos) << text;
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --resume " + tmp("missing.ckpt"));
  EXPECT_NE(rc, 0);
  fs::remove(ckpt);
}
