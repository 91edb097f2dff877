// `simhuman crowd SCENE --video FILE` (app/cmd_crowd.cpp, app/crowd_view.hpp): a
// short filmed run writes a playable MP4 with the frames it says (ffprobe counts
// them where it is installed, else the file's size is checked) and still prints the
// crowd's report; bad flags (--follow past the last person, odd sizes, video flags
// without --video, unknown flags) are clear errors. `simhuman render` of a crowd
// scene draws its plan and people. Renders headlessly through EGL.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "run_simhuman.hpp"

namespace {
namespace fs = std::filesystem;
using simhuman::testing_cli::run_simhuman;

const fs::path kScenes = SIMHUMAN_SOURCE_DIR "/data/scenes";

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("simhuman-crowdvideo-" + std::to_string(::getpid()) + "-" + name)).string();
}

// ffprobe's frame count of a video, or −1 when ffprobe is not there.
int probe_frames(const std::string& file) {
  if (std::system("command -v ffprobe > /dev/null 2>&1") != 0) return -1;
  const std::string cmd =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames "
      "-of default=nokey=1:noprint_wrappers=1 '" +
      file + "'";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  int n = -1;
  if (std::fscanf(p, "%d", &n) != 1) n = -2;
  pclose(p);
  return n;
}
}  // namespace

TEST(CrowdVideo, WritesAPlayableFileAndTheReport) {
  const std::string mp4 = tmp("head_on.mp4");
  const auto [rc, text] = run_simhuman("crowd " + (kScenes / "crowd" / "head_on.json").string() + " --video " + mp4 +
                                       " --seconds 2 --fps 10 --width 160 --height 90");
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("20 frames at 10 fps, 160x90"), std::string::npos) << text;
  EXPECT_NE(text.find("out by the exits"), std::string::npos) << text;  // the report after the video
  ASSERT_TRUE(fs::exists(mp4));
  EXPECT_GT(fs::file_size(mp4), 1000u);
  const int frames = probe_frames(mp4);
  if (frames != -1) {
    EXPECT_EQ(frames, 20);
  }
  fs::remove(mp4);
}

TEST(CrowdVideo, BadFlagsAreClearErrors) {
  const std::string scene = (kScenes / "crowd" / "head_on.json").string(), mp4 = tmp("bad.mp4");
  auto [rc, text] = run_simhuman("crowd " + scene + " --video " + mp4 + " --seconds 1 --follow 2");
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("--follow 2: the crowd has 2 people (0..1)"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(mp4));  // refused before ffmpeg starts
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --video " + mp4 + " --width 161");
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("even"), std::string::npos) << text;
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --follow 1");
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("only with --video"), std::string::npos) << text;
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --video " + mp4 + " --frobnicate");
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("--frobnicate"), std::string::npos) << text;
  std::tie(rc, text) = run_simhuman("crowd " + scene + " --video " + mp4 + " --fps 0");
  EXPECT_NE(rc, 0);
  EXPECT_NE(text.find("--fps"), std::string::npos) << text;
}

TEST(CrowdVideo, RenderDrawsACrowdSceneAndFollows) {
  const std::string png = tmp("evac.png");
  const auto [rc, text] = run_simhuman("render " + (kScenes / "evacuation.json").string() + " --out " + png +
                                       " --width 320 --height 180 --follow 5");
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("trace camera, 300 humans"), std::string::npos) << text;
  EXPECT_TRUE(fs::exists(png));
  fs::remove(png);
  const auto [rc2, text2] = run_simhuman("render " + (kScenes / "evacuation.json").string() + " --out " + png +
                                         " --follow 300");
  EXPECT_NE(rc2, 0);
  EXPECT_NE(text2.find("the scene has 300 humans"), std::string::npos) << text2;
}
