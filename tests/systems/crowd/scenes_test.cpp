// The shipped crowd scenes (data/scenes/crowd/, data/scenes/evacuation.json) run
// through CrowdRun and checked against the RiMEA guideline's test criteria and the
// crowd issue's own (docs/crowds.md §4): travel times, nobody inside a wall, no two
// bodies overlapping by more than 1 cm, everyone arriving, evacuation-time ratios,
// where the congestion forms, the order of the routes, the timed events, and the
// same world on one thread and on two. Dense scenes move people as points (the
// behaviour level of detail): the walk machine's realisation of dense avoidance is
// measured, not yet asserted (docs/crowds.md §8).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "io/scene.hpp"
#include "systems/crowd/plots.hpp"
#include "systems/crowd/run.hpp"

using namespace simhuman;
using namespace simhuman::crowd;

namespace {

io::Scene scene(const std::string& name) {
  return io::read_scene(std::filesystem::path(SIMHUMAN_SOURCE_DIR) / "data" / "scenes" / name);
}

// One thread: the crowd is the same on any number (SameWorldOnOneAndTwoThreads checks
// it), ctest already runs two tests at once, and a test that starts no threads stays
// out of the ThreadSanitizer run, where a 1000-person room takes minutes.
CrowdRunOptions points() {
  CrowdRunOptions o;
  o.threads = 1;
  o.walkers = false;
  return o;
}

void expect_clean(const CrowdStats& st, const std::string& what) {
  EXPECT_EQ(st.overlaps_deeper_than_1cm, 0u) << what << ": deepest overlap " << st.max_overlap << " m";
  EXPECT_EQ(st.inside_walls, 0u) << what << ": deepest into a wall " << st.max_wall_depth << " m";
}

// Everyone who stays at a goal got there; within twice its own free-walk time
// (straight-line distance at its free speed, plus a second to slow down and
// stop): all but `late` of them, and those within 2.2 times.
void expect_arrived_in_time(CrowdRun& r, const std::string& what, std::size_t late) {
  const FloorPlan& plan = *r.scene().plan;
  std::size_t n = 0, over = 0;
  double worst = 0;
  r.world().each<const CrowdMember>([&](const CrowdMember& m) {
    ++n;
    ASSERT_EQ(m.phase, CrowdPhase::arrived) << what << ": person " << m.id;
    const glm::vec2 goal = plan.goals[m.goal].waypoints.back();
    const double free = glm::distance(m.start, goal) / m.free_speed + 1.0;
    const double took = m.end_time - m.start_time;
    if (took > 2 * free) ++over;
    worst = std::max(worst, took / free);
    EXPECT_LE(took, 2.2 * free) << what << ": person " << m.id;
  });
  EXPECT_EQ(n, r.people().size()) << what;
  EXPECT_LE(over, late) << what << ": people later than twice their free-walk time";
  std::printf("%s: %zu of %zu later than twice their free-walk time, the latest %.2f times\n", what.c_str(), over, n,
              worst);
}

double evacuation_time(const CrowdStats& st) {
  double t = 0;
  for (const ExitCount& e : st.exits) t = std::max(t, e.last);
  return t;
}

}  // namespace

TEST(CrowdScenes, Rimea1CorridorTravelTimeWithTheWalkMachine) {
  CrowdRun r(scene("crowd/rimea1_corridor.json"));
  r.run_for(60);
  const CrowdStats& st = r.stats();
  ASSERT_EQ(st.left, 1u);
  EXPECT_GE(st.travel_times[0], 26.0);
  EXPECT_LE(st.travel_times[0], 34.0);
  EXPECT_LT(st.max_foot_skate, 0.02f);
  expect_clean(st, "rimea1");
}

TEST(CrowdScenes, HeadOnWalkersPassWithoutTouching) {
  CrowdRun r(scene("crowd/head_on.json"));
  r.run_for(60);
  const CrowdStats& st = r.stats();
  EXPECT_EQ(st.left, 2u);
  for (double t : st.travel_times) EXPECT_LT(t, 2 * 18.0 / 1.0);
  EXPECT_LT(st.max_foot_skate, 0.02f);
  expect_clean(st, "head-on walkers");
}

// RiMEA test 4: the fundamental diagram. The corridor filled at each density; the
// mean speed and density in the 2 m × 2 m area over 60 s after 10 s against
// Weidmann's curve at the density measured there (docs/crowds.md §4).
TEST(CrowdScenes, Rimea4SpeedFallsWithDensityAsWeidmann) {
  const io::Scene base = scene("crowd/rimea4_fundamental.json");
  double squares = 0, last_speed = 10;
  const double densities[] = {0.5, 1, 2, 3, 3.9};  // 3.9 set is 4 measured; 4 set does not fit
  for (const double rho : densities) {
    io::Scene s = base;
    s.plan.regions[0].density = static_cast<float>(rho);
    CrowdRun r(s, points());
    r.run_for(70);
    double density = 0, speed = 0;
    int samples = 0, occupied = 0;
    for (const AreaSample& a : r.stats().areas.at(0)) {
      if (a.time < 10) continue;
      density += a.density;
      ++samples;
      if (a.people == 0) continue;
      speed += a.speed;
      ++occupied;
    }
    ASSERT_GE(samples, 119) << "density " << rho;
    ASSERT_GT(occupied, samples / 2) << "density " << rho << ": the area was mostly empty";
    density /= samples;
    speed /= occupied;
    const double w = weidmann_speed(density);
    std::printf("rimea4: set %.1f /m2: measured %.2f /m2, %.3f m/s; Weidmann %.3f m/s\n", rho, density, speed, w);
    squares += (speed - w) * (speed - w);
    EXPECT_LT(speed, last_speed) << "density " << rho << ": speed must fall with density";
    last_speed = speed;
  }
  const double rmse = std::sqrt(squares / std::size(densities));
  std::printf("rimea4: RMSE %.3f m/s\n", rmse);
  EXPECT_LE(rmse, 0.15);
}

TEST(CrowdScenes, Rimea6CornerNobodyInsideTheWallAllArrive) {
  CrowdRun r(scene("crowd/rimea6_corner.json"), points());
  r.run_for(120);
  EXPECT_EQ(r.stats().left, 20u);
  expect_clean(r.stats(), "rimea6");
}

TEST(CrowdScenes, CrossingAtRightAnglesAndTheTwoWayHallway) {
  for (const char* name : {"crowd/crossing_90.json", "crowd/hallway_200.json"}) {
    CrowdRun r(scene(name), points());
    r.run_for(300);
    EXPECT_EQ(r.stats().left, r.people().size()) << name;
    EXPECT_EQ(r.stats().overlaps_deeper_than_1cm, 0u) << name;
    EXPECT_EQ(r.stats().inside_walls, 0u) << name;
  }
}

TEST(CrowdScenes, CircleOfHundredSwapsSides) {
  CrowdRun r(scene("crowd/circle_100.json"), points());
  r.run_for(120);
  expect_clean(r.stats(), "circle");
  // Ten of the 100 take 2.0–2.2 times (docs/crowds.md §7): keeping right, which
  // breaks the symmetry, starts only once people meet those coming the other way.
  expect_arrived_in_time(r, "circle", 10);
}

TEST(CrowdScenes, Rimea9TwoExitsTakeAboutTwiceAsLongAsFour) {
  CrowdRun four(scene("crowd/rimea9_room_4exits.json"), points());
  four.run_for(600);
  CrowdRun two(scene("crowd/rimea9_room_2exits.json"), points());
  two.run_for(900);
  ASSERT_EQ(four.stats().left, 1000u);
  ASSERT_EQ(two.stats().left, 1000u);
  const double ratio = evacuation_time(two.stats()) / evacuation_time(four.stats());
  EXPECT_GE(ratio, 1.6);
  EXPECT_LE(ratio, 2.4);
  EXPECT_EQ(four.stats().overlaps_deeper_than_1cm, 0u);
}

TEST(CrowdScenes, Rimea12CongestionOnlyInTheFirstRoom) {
  CrowdRun r(scene("crowd/rimea12_rooms.json"), points());
  r.run_for(600);
  const CrowdStats& st = r.stats();
  const FloorPlan& plan = *r.scene().plan;
  EXPECT_EQ(st.left, 150u);
  auto peak = [&](const std::string& area) {
    for (std::size_t a = 0; a < plan.areas.size(); ++a)
      if (plan.areas[a].name == area) {
        float m = 0;
        for (const AreaSample& s : st.areas[a]) m = std::max(m, s.density);
        return m;
      }
    ADD_FAILURE() << "no area " << area;
    return 0.0f;
  };
  EXPECT_GT(peak("room1_before_corridor"), 2.0f);  // a jam before the corridor
  EXPECT_LT(peak("room2"), 1.0f);                  // none after it
  EXPECT_LT(peak("room2_before_exit"), peak("room1_before_corridor"));
}

TEST(CrowdScenes, Rimea15ShortBeforeCornerBeforeLong) {
  double t[3];
  const char* names[3] = {"crowd/rimea15_short.json", "crowd/rimea15_corner.json", "crowd/rimea15_long.json"};
  for (int i = 0; i < 3; ++i) {
    CrowdRun r(scene(names[i]), points());
    r.run_for(600);
    ASSERT_EQ(r.stats().left, 500u) << names[i];
    t[i] = evacuation_time(r.stats());
  }
  EXPECT_LE(t[0], t[1]);
  EXPECT_LE(t[1], t[2]);
}

TEST(CrowdScenes, EvacuationNorthExitOpensOnlyAtItsEventAndTheFireIsAvoided) {
  CrowdRun r(scene("evacuation.json"), points());
  r.run_for(300);
  const CrowdStats& st = r.stats();
  const FloorPlan& plan = *r.scene().plan;
  for (std::size_t k = 0; k < plan.exits.size(); ++k) {
    EXPECT_GT(st.exits[k].count, 0u) << plan.exits[k].name;
    if (plan.exits[k].name == "north") {
      EXPECT_GE(st.exits[k].first, 25.0);
    }
  }
  // A few brief contacts where the fire closes in on people (docs/crowds.md §7).
  EXPECT_LT(st.overlaps_deeper_than_1cm, 50u);
  EXPECT_LT(st.max_overlap, 0.03f);
  EXPECT_GT(st.left, 250u);  // all but some of those the fire cut off
  EXPECT_FALSE(r.scene().fires.empty());
}

// Once everyone has left, the world holds nobody: the hash still tells runs apart
// by their record (who left when, by which exit), and equal runs still agree.
TEST(CrowdScenes, TheHashOfARunEveryoneLeftTellsRunsApart) {
  const io::Scene s = scene("crowd/head_on.json");
  auto finished = [&](std::uint64_t seed) {
    CrowdRunOptions o = points();
    o.seed = seed;
    CrowdRun r(s, o);
    r.run_for(120);
    EXPECT_EQ(r.remaining(), 0u) << "seed " << seed;
    return r.world_hash();
  };
  const std::uint64_t a = finished(1), b = finished(2), again = finished(1);
  EXPECT_NE(a, b);
  EXPECT_EQ(a, again);
}

TEST(CrowdScenes, SameWorldOnOneAndTwoThreads) {
  // Full humans on the walk machine: every system, the joints included.
  io::Scene s = scene("crowd/crossing_90.json");
  CrowdRunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  CrowdRun a(s, one), b(s, two);
  a.run_for(8);
  b.run_for(8);
  EXPECT_EQ(a.world_hash(), b.world_hash());
  EXPECT_EQ(a.stats().overlaps_deeper_than_1cm, b.stats().overlaps_deeper_than_1cm);
}

TEST(CrowdScenes, BadScenesGiveErrorsNamingTheFile) {
  io::Scene s = scene("crowd/head_on.json");
  s.plan.regions.clear();
  EXPECT_THROW(CrowdRun(s, {}), CrowdError);
  s = scene("crowd/head_on.json");
  s.plan.regions[0].count = 5000;  // more people than fit
  try {
    CrowdRun r(s, {});
    FAIL();
  } catch (const CrowdError& e) {
    EXPECT_NE(std::string(e.what()).find("head_on.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("region '" + s.plan.regions[0].name + "'"), std::string::npos) << e.what();
  }
}
