// `simhuman sim`: a scene's balls bounce with apexes falling by e², printed as JSON;
// bad scenes fail with the file and line named.
#include <gtest/gtest.h>

#include <cstdio>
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

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(SimCommand, ApexHeightsFallByRestitutionSquared) {
  const fs::path scene = write("simhuman-sim-drop.json", R"({
    "room": {"half_x": 3, "half_z": 3, "restitution": 1.0},
    "balls": [{"position": [0, 1.61, 0], "restitution": 0.7}]
  })");
  const auto [rc, text] = run_simhuman("sim " + scene.string() + " --seconds 8 --json");
  ASSERT_EQ(rc, 0) << text;
  const auto j = nlohmann::json::parse(text);
  ASSERT_EQ(j["balls"].size(), 1u);
  const auto& b = j["balls"][0];
  EXPECT_EQ(b["restitution"].get<double>(), 0.7);
  const std::vector<double> apex = b["apex_heights"];
  ASSERT_GE(apex.size(), 6u);
  EXPECT_NEAR(apex[0], 1.5 * 0.49, 1e-6);
  for (std::size_t k = 1; k < 6; ++k) EXPECT_NEAR(apex[k] / apex[k - 1], 0.49, 0.0049);
  EXPECT_NEAR(b["position"][1].get<double>(), 0.11, 1e-6) << "at rest on the floor at the end";
  fs::remove(scene);
}

// The README's physics check on the shipped room (two humans standing, one ball).
TEST(SimCommand, ShippedRoomSceneBouncesByEffectiveRestitutionSquared) {
  const auto [rc, text] = run_simhuman("sim " SIMHUMAN_SOURCE_DIR "/data/scenes/room.json --seconds 30 --json");
  ASSERT_EQ(rc, 0) << text;
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["humans"].get<int>(), 2);
  const auto& b = j["balls"][0];
  const double e = b["effective_restitution"].get<double>();
  const std::vector<double> apex = b["apex_heights"];
  ASSERT_GE(apex.size(), 5u);
  for (std::size_t k = 1; k < 5; ++k) EXPECT_NEAR(apex[k] / apex[k - 1], e * e, 0.01 * e * e);
  EXPECT_TRUE(b["resting"].get<bool>());
}

TEST(SimCommand, BadSceneNamesFileAndLine) {
  const fs::path scene = write("simhuman-sim-bad.json", "{\n  \"balls\": [{\"radius\": 0}]\n}\n");
  const auto [rc, text] = run_simhuman("sim " + scene.string());
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("simhuman-sim-bad.json:2:"), std::string::npos) << text;
  EXPECT_NE(text.find("radius"), std::string::npos) << text;
  fs::remove(scene);
  EXPECT_EQ(run_simhuman("sim /nonexistent.json").first, 2) << "a missing file is a usage error";
  EXPECT_EQ(run_simhuman("sim " + scene.string() + " --dt -1").first, 2);
}

TEST(SimCommand, MissingModelNamesTheSceneFileAndField) {
  const fs::path scene = write("simhuman-sim-nomodel.json", "{\n  \"humans\": [{\"model\": \"nope.dat\"}]\n}\n");
  const auto [rc, text] = run_simhuman("sim " + scene.string());
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("simhuman-sim-nomodel.json:2:24: humans[0].model: cannot open '"), std::string::npos) << text;
  EXPECT_NE(text.find("nope.dat"), std::string::npos) << text;
  fs::remove(scene);
}

// `simhuman stress`: the point-walker load counts its wall contacts and floor
// bounces from the RoomHit events, and the two-thread run replays identically on one.
TEST(StressCommand, CountsFromEventsAndReplaysIdentically) {
  const auto [rc, out] = run_simhuman("stress --people 300 --balls 60 --seconds 5 --threads 2");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("identical, the run is deterministic"), std::string::npos) << out;
  unsigned long long walls = 0, bounces = 0;
  const auto at = out.find("wall contacts: ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "wall contacts: %llu, ball bounces on the floor (impact > 0.5 m/s): %llu",
                        &walls, &bounces),
            2)
      << out;
  EXPECT_GT(walls, 0u);
  EXPECT_GT(bounces, 60u) << "every ball falls and bounces at least once";
}
