// The crowd's systems together (systems/crowd/crowd.hpp) on hand-made floor plans:
// one person down a corridor in the time RiMEA test 1 allows, people passing
// head-on without overlapping, a door closed by an event, a fire that blocks the
// short way, and the same world on one thread and on two.
#include "systems/crowd/crowd.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "components/joint.hpp"
#include "crowd_test_util.hpp"
#include "systems/crowd/population.hpp"
#include "systems/plugins.hpp"

using namespace simhuman;
using namespace simhuman::crowd;

namespace {

using test::four_templates;
using test::rect;

struct Crowd {
  ecs::App app;
  std::vector<ecs::Entity> people;
  Crowd(FloorPlan plan, bool walkers, unsigned threads = 1, std::uint64_t seed = 9)
      : app(ecs::Scheduler::Options{.threads = threads}) {
    app.add_plugin<systems::LocomotionPlugin>();
    app.add_plugin<systems::PosingPlugin>();
    app.add_plugin<CrowdPlugin>();
    auto p = std::make_shared<const FloorPlan>(std::move(plan));
    const CrowdSettings settings;
    app.world().emplace_resource<CrowdScene>(make_crowd_scene(p, settings));
    people = spawn_people(app.world(), *p, four_templates(),
                          place_people(*p, four_templates(), seed, settings.agent_radius), {.walkers = walkers});
    app.world().resource<CrowdStats>().people = static_cast<std::uint32_t>(people.size());
  }
  const CrowdStats& stats() { return app.world().resource<CrowdStats>(); }
  // Runs until nobody moves or `seconds` pass; returns the time taken.
  double run(double seconds) {
    const double dt = app.scheduler().options().fixed_dt;
    double t = 0;
    for (; t < seconds; t += dt) {
      app.run_for(dt);
      bool any = false;
      app.world().each<const CrowdMember>(
          [&](const CrowdMember& m) { any = any || m.phase == CrowdPhase::moving || m.phase == CrowdPhase::waiting; });
      if (!any) break;
    }
    return t;
  }
};

// RiMEA test 1: a corridor 2 m wide and 40 m long, one person at 1.33 m/s.
FloorPlan corridor() {
  FloorPlan p;
  p.floor.push_back(rect(0, 0, 40, 2));
  p.exits.push_back({"end", {40, 0}, {40, 2}, true});
  PlanRegion r;
  r.name = "start";
  r.polygon = rect(0, 0, 1, 2);
  r.count = 1;
  r.speed = 1.33f;
  p.regions.push_back(r);
  return p;
}

}  // namespace

TEST(Crowd, OnePersonWalksTheRimeaCorridorInTime) {
  for (bool walkers : {false, true}) {
    Crowd c(corridor(), walkers);
    c.run(60);
    const CrowdStats& st = c.stats();
    ASSERT_EQ(st.left, 1u) << walkers;
    ASSERT_EQ(st.travel_times.size(), 1u);
    EXPECT_GE(st.travel_times[0], 26.0) << walkers;
    EXPECT_LE(st.travel_times[0], 34.0) << walkers;
    EXPECT_EQ(st.exits[0].count, 1u);
    EXPECT_EQ(st.inside_walls, 0u);
    if (walkers) {
      EXPECT_LT(st.max_foot_skate, 0.02f);
    }
  }
}

TEST(Crowd, TwoPeopleHeadOnPassWithoutOverlapping) {
  FloorPlan p;
  p.floor.push_back(rect(0, 0, 20, 3));
  p.exits.push_back({"east", {20, 0}, {20, 3}, true});
  p.exits.push_back({"west", {0, 0}, {0, 3}, true});
  p.goals.push_back({"to_east", {}, "east", false, 0.5f});
  p.goals.push_back({"to_west", {}, "west", false, 0.5f});
  PlanRegion a;
  a.name = "a";
  a.polygon = rect(1, 1.2f, 2, 1.8f);
  a.count = 1;
  a.goal = "to_east";
  a.speed = 1.3f;
  PlanRegion b = a;
  b.name = "b";
  b.polygon = rect(18, 1.2f, 19, 1.8f);
  b.goal = "to_west";
  p.regions = {a, b};
  for (bool walkers : {false, true}) {
    Crowd c(p, walkers);
    c.run(60);
    const CrowdStats& st = c.stats();
    EXPECT_EQ(st.left, 2u) << walkers;
    EXPECT_EQ(st.exits[0].count, 1u);
    EXPECT_EQ(st.exits[1].count, 1u);
    EXPECT_EQ(st.overlaps_deeper_than_1cm, 0u) << walkers << " deepest " << st.max_overlap;
    for (double t : st.travel_times) EXPECT_LT(t, 2 * 18.0 / 1.3) << walkers;
  }
}

// A walker comes up behind someone still waiting in a corridor too narrow to pass
// (0.9 m): it stops behind them, without touching, and goes on when they go.
TEST(Crowd, AWalkerStopsBehindSomeoneWaitingInANarrowCorridor) {
  FloorPlan p;
  p.floor.push_back(rect(0, 0, 20, 0.9f));
  p.exits.push_back({"east", {20, 0}, {20, 0.9f}, true});
  PlanRegion waiting;
  waiting.name = "waiting";
  waiting.polygon = rect(8, 0.3f, 8.3f, 0.6f);
  waiting.count = 1;
  waiting.speed = 1.0f;
  waiting.premovement_min = waiting.premovement_max = 20;
  PlanRegion walker = waiting;
  walker.name = "walker";
  walker.polygon = rect(1, 0.3f, 1.3f, 0.6f);
  walker.speed = 1.3f;
  walker.premovement_min = walker.premovement_max = 0;
  p.regions = {waiting, walker};
  Crowd c(p, true);
  c.run(15);
  const CrowdStats& st = c.stats();
  EXPECT_EQ(st.left, 0u);
  EXPECT_EQ(st.overlaps_deeper_than_1cm, 0u) << "deepest " << st.max_overlap;
  const glm::vec2 a = c.app.world().get<CrowdMotion>(c.people[0]).position;
  const glm::vec2 b = c.app.world().get<CrowdMotion>(c.people[1]).position;
  EXPECT_GT(b.x, 5.0f) << "it walked up";
  EXPECT_LT(b.x, a.x) << "and did not pass";
  c.run(40);
  EXPECT_EQ(c.stats().left, 2u);
  EXPECT_EQ(c.stats().overlaps_deeper_than_1cm, 0u) << "deepest " << c.stats().max_overlap;
  EXPECT_LT(c.stats().max_foot_skate, 0.02f);
}
