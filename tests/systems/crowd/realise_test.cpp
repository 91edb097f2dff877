// The walk machine realising a crowd's requested velocity (systems/crowd/realise.hpp)
// on the shipped man: speed, heading, stopping, slow walking, and feet that stay
// planted while it does.
#include "systems/crowd/realise.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "app/sim/simulation.hpp"
#include "systems/crowd/crowd.hpp"
#include "systems/sets.hpp"
#include "systems/walk.hpp"

using namespace simhuman;
using namespace simhuman::crowd;

namespace {

const std::filesystem::path kData = std::filesystem::path(SIMHUMAN_SOURCE_DIR) / "data";

struct Walking {
  Simulation sim;
  ecs::Entity man;
  explicit Walking(SimulationOptions o = {})
      : sim([&] {
          o.room_half_x = o.room_half_z = 40;
          return o;
        }()) {
    man = sim.add_human(kData / "man.dat", {0, 0, -30});
    ecs::World& w = sim.world();
    const Walker& wk = w.get<Walker>(man);
    w.set(man, CrowdMember{.phase = CrowdPhase::moving});
    w.set(man, VelocityWalker{.step0 = wk.step_length, .cadence0 = wk.cadence});
    w.set(man, RequestedVelocity{});
    w.set(man, CrowdMotion{.position = {0.0f, -30.0f}});
    auto& s = sim.scheduler();
    s.add("crowd.realise", ecs::Stage::FixedUpdate, realise_velocity_system).in_set(systems::sets::steer);
    s.add("crowd.sense", ecs::Stage::FixedUpdate, crowd_sense_system).in_set(systems::sets::measure);
  }
  void ask(glm::vec2 v) { sim.world().get<RequestedVelocity>(man).value = v; }
  const CrowdMotion& motion() { return sim.world().get<CrowdMotion>(man); }
  float heading() { return sim.world().get<RootTransform>(man).heading; }
  float skate() { return sim.world().get<FootSkate>(man).max; }
};

float len(glm::vec2 v) { return std::hypot(v.x, v.y); }

}  // namespace

TEST(RealiseVelocity, WalksAtTheRequestedSpeedAndDirection) {
  Walking t;
  t.ask({0.0f, 1.3f});
  t.sim.step(2.0);
  const glm::vec2 p0 = t.motion().position;
  t.sim.step(4.0);
  const glm::vec2 p1 = t.motion().position;
  EXPECT_NEAR((p1.y - p0.y) / 4.0f, 1.3f, 0.08f);  // mean speed over whole steps
  EXPECT_NEAR(p1.x - p0.x, 0.0f, 0.1f);
  EXPECT_NEAR(t.motion().velocity.y, 1.3f, 0.35f);
  EXPECT_LT(t.skate(), 0.02f);
}

TEST(RealiseVelocity, FollowsATurnOfTheRequestOnThePlantedFoot) {
  Walking t;
  t.ask({0.0f, 1.2f});
  t.sim.step(3.0);
  const std::uint32_t turns = t.sim.world().get<Walker>(t.man).turns;
  t.ask({1.2f, 0.0f});  // to +X: heading π/2, a quarter turn to the left
  t.sim.step(3.0);
  EXPECT_NEAR(wrap_angle(t.heading() - 1.5707963f), 0.0f, 0.06f);
  EXPECT_GT(t.sim.world().get<Walker>(t.man).turns, turns);
  const glm::vec2 p0 = t.motion().position;
  t.sim.step(2.0);
  const glm::vec2 d = t.motion().position - p0;
  EXPECT_GT(d.x, 2.0f);
  EXPECT_NEAR(d.y, 0.0f, 0.15f);
  EXPECT_LT(t.skate(), 0.02f);
}

TEST(RealiseVelocity, StopsWhenAskedToStandAndSetsOffAgain) {
  Walking t;
  t.ask({0.0f, 1.3f});
  t.sim.step(3.0);
  t.ask({0.0f, 0.0f});
  t.sim.step(2.0);
  EXPECT_EQ(systems::walk_state(t.sim.world(), t.man), WalkState::stationary);
  const glm::vec2 p = t.motion().position;
  t.sim.step(1.0);
  EXPECT_LT(len(t.motion().position - p), 1e-4f);
  EXPECT_LT(len(t.motion().velocity), 0.05f);
  t.ask({0.0f, -1.0f});  // behind it: turns on the spot, then walks
  t.sim.step(5.0);
  EXPECT_NEAR(wrap_angle(t.heading() - 3.1415927f), 0.0f, 0.06f);
  EXPECT_LT(t.motion().position.y, p.y - 1.5f);
  EXPECT_LT(t.skate(), 0.02f);
}

TEST(RealiseVelocity, WalksSlowlyWithShortSlowSteps) {
  Walking t;
  t.ask({0.0f, 0.5f});
  t.sim.step(3.0);
  const glm::vec2 p0 = t.motion().position;
  t.sim.step(6.0);
  EXPECT_NEAR((t.motion().position.y - p0.y) / 6.0f, 0.5f, 0.06f);
  const Walker& wk = t.sim.world().get<Walker>(t.man);
  const VelocityWalker& vw = t.sim.world().get<VelocityWalker>(t.man);
  EXPECT_LT(wk.step_length, vw.step0 * 0.8f);
  EXPECT_LT(wk.cadence, vw.cadence0 * 0.8f);
  EXPECT_LT(t.skate(), 0.02f);
}

TEST(RealiseVelocity, PaceKeepsTheRatioOfStepToCadenceAndRoundsToACentimetre) {
  const VelocityWalker vw{.step0 = 0.7f, .cadence0 = 1.9f};
  for (float v : {0.4f, 0.8f, 1.33f, 1.6f}) {
    const Pace p = pace_for(vw, 0.9f, v);
    EXPECT_NEAR(p.step_length * p.cadence, v, 1e-4f) << v;
    EXPECT_NEAR(std::round(p.step_length * 100) / 100, p.step_length, 1e-6f) << v;
    EXPECT_NEAR(p.step_length / p.cadence, 0.7f / 1.9f, 0.02f) << v;
  }
  EXPECT_GE(pace_for(vw, 0.9f, 0.05f).step_length, 0.25f);  // never shorter than the legs allow
}

TEST(RealiseVelocity, WaitingPeopleStand) {
  Walking t;
  t.sim.world().get<CrowdMember>(t.man).phase = CrowdPhase::waiting;
  t.ask({0.0f, 1.3f});
  t.sim.step(2.0);
  EXPECT_EQ(systems::walk_state(t.sim.world(), t.man), WalkState::stationary);
}

TEST(RealiseVelocity, ClearRunStopsABodyARadiusFromAWall) {
  const ObstacleSet wall(std::vector<PlanPolygon>{{{-5, 1}, {5, 1}}}, 1.0f);
  const float r = 0.2f;
  EXPECT_NEAR(clear_run(wall, {0, 0}, {0, 1}, 2.0f, r), 0.8f, 0.021f);  // up to a radius short of it
  EXPECT_EQ(clear_run(wall, {0, 0}, {1, 0}, 2.0f, r), 2.0f);            // along it
  EXPECT_EQ(clear_run(wall, {0, 0}, {0, 1}, 0.5f, r), 0.5f);            // short of it anyway
  EXPECT_EQ(clear_run(wall, {0, 0.9f}, {0, -1}, 1.0f, r), 1.0f);        // already too near: away is fine
  EXPECT_EQ(clear_run(wall, {0, 0.9f}, {0, 1}, 1.0f, r), 0.0f);         // but not nearer
  EXPECT_EQ(clear_run(ObstacleSet{}, {0, 0}, {0, 1}, 3.0f, r), 3.0f);
}

// Asked to walk straight at a wall (nobody avoiding for it), a walker plans each
// step to fit: it stops with its body clear of the wall, its feet planted.
TEST(RealiseVelocity, AWalkerAskedIntoAWallStopsClearOfIt) {
  Walking t;
  ecs::World& w = t.sim.world();
  crowd::CrowdScene scene;
  scene.obstacles = ObstacleSet(std::vector<PlanPolygon>{{{-5, -25}, {5, -25}}}, 1.0f);
  w.emplace_resource<crowd::CrowdScene>(std::move(scene));
  t.ask({0, 1.3f});
  t.sim.step(8.0);
  const float radius = w.get<CrowdMember>(t.man).radius;
  const glm::vec2 p = t.motion().position;
  EXPECT_GT(p.y, -28.0f) << "it walked";
  EXPECT_LE(p.y, -25.0f - radius) << "its body reached into the wall";
  EXPECT_LT(len(t.motion().velocity), 0.05f) << "and stands there";
  EXPECT_LT(t.skate(), 0.02f);
}

// Someone close ahead of a walker in mid-step (RequestedVelocity::ahead shorter than
// the rest of its step and the half step of stopping): it halts within the step and
// goes less far than finishing it and stopping would take it.
TEST(RealiseVelocity, AWalkerHaltsWithinItsStepWhenSomeoneIsCloseAhead) {
  Walking t;
  ecs::World& w = t.sim.world();
  t.ask({0.0f, 1.3f});
  t.sim.step(3.0);
  while (w.get<Walker>(t.man).phase < 0.2f || w.get<Walker>(t.man).phase > 0.4f) t.sim.step(1.0 / 60);
  const float normal = systems::stopping_distance(w.get<Walker>(t.man));
  const glm::vec2 p = t.motion().position;
  w.get<RequestedVelocity>(t.man).ahead = 0.3f;
  t.sim.step(1.0 / 60);
  EXPECT_EQ(systems::walk_state(w, t.man), WalkState::stopping) << "at once, not at the footfall";
  t.ask({0.0f, 0.0f});
  t.sim.step(2.0);
  EXPECT_EQ(systems::walk_state(w, t.man), WalkState::stationary);
  const float went = t.motion().position.y - p.y;
  EXPECT_LT(went, normal - 0.25f);
  EXPECT_LT(went, 0.3f) << "within the room it had";
  EXPECT_LT(t.skate(), 0.02f);
}

// Asked to go to its side, a standing walker side-steps that way (its heading kept)
// where the step fits, and turns on the spot where it does not: someone stands there.
TEST(RealiseVelocity, AStandingWalkerSideStepsTowardsARequestToItsSide) {
  for (const bool blocked : {false, true}) {
    SCOPED_TRACE(blocked ? "someone beside it" : "room beside it");
    Walking t;
    ecs::World& w = t.sim.world();
    t.sim.step(0.5);
    const float h = t.heading();
    const glm::vec2 p = t.motion().position;
    // Heading 0 faces +Z; the body's left is +X.
    t.ask({0.5f, 0.0f});
    if (blocked) {
      RequestedVelocity& rv = w.get<RequestedVelocity>(t.man);
      rv.nearby[0] = glm::vec3(p.x + 0.55f, p.y, 0.22f);
      rv.nearby_count = 1;
    }
    t.sim.step(1.0 / 60);
    const WalkState st = systems::walk_state(w, t.man);
    if (!blocked) {
      EXPECT_EQ(st, WalkState::side_left);
      // At the natural cadence, whatever pace the slow request would ask: two half
      // steps of 1/cadence0 (a jam's slow cadence made one side step take 3 s).
      t.ask({0.0f, 0.0f});
      const float cadence0 = w.get<VelocityWalker>(t.man).cadence0;
      t.sim.step(2.0 / cadence0 + 0.1);
      EXPECT_EQ(systems::walk_state(w, t.man), WalkState::stationary);
      t.sim.step(3.0);
      const float step = w.get<Walker>(t.man).gait->side_step;
      EXPECT_NEAR(t.motion().position.x - p.x, step, 0.02f);
      EXPECT_NEAR(t.motion().position.y, p.y, 0.02f);
      EXPECT_NEAR(t.heading(), h, 1e-4f);
    } else {
      EXPECT_NE(st, WalkState::side_left);
      EXPECT_TRUE(st == WalkState::rotate_left_leg || st == WalkState::stationary) << systems::walk_state_name(st);
    }
    EXPECT_LT(t.skate(), 0.02f);
  }
}

// A turn on the spot swings the body round a foot: where that would take it into
// someone standing close, it does not turn (it steps aside, or waits), and it keeps
// clear of them.
TEST(RealiseVelocity, ATurnOnTheSpotThatWouldSwingIntoSomeoneWaits) {
  for (const bool close : {false, true}) {
    SCOPED_TRACE(close ? "someone close" : "nobody close");
    Walking t;
    ecs::World& w = t.sim.world();
    t.sim.step(0.5);
    const glm::vec2 p = t.motion().position;
    t.ask({0.0f, -1.0f});  // behind it: a half turn
    RequestedVelocity& rv = w.get<RequestedVelocity>(t.man);
    // Just clear of its body in front of it, where a left turn about the left foot
    // (on its +X side) swings the hips.
    const float r = w.get<CrowdMember>(t.man).radius;
    rv.nearby[0] = glm::vec3(p.x, p.y + 2 * r + 0.022f, r);
    rv.nearby_count = close ? 1 : 0;
    t.sim.step(1.0 / 60);
    const Walker& wk = w.get<Walker>(t.man);
    EXPECT_EQ(systems::is_turning(wk), !close);
    if (!close) continue;
    float nearest = 1e9f;
    for (int i = 0; i < 120; ++i) {
      t.sim.step(1.0 / 60);
      nearest = std::min(nearest, glm::distance(t.motion().position, glm::vec2(rv.nearby[0].x, rv.nearby[0].y)));
    }
    EXPECT_GE(nearest, 2 * r + 0.01f);
    EXPECT_LT(t.skate(), 0.02f);
  }
}

// Held by the avoidance below the speed that sets it off while it would rather go
// (a jam), a walker waits `patience`, then steps the preferred way, slowly.
TEST(RealiseVelocity, AWalkerHeldBackStepsThePreferredWayAfterItsPatience) {
  Walking t;
  ecs::World& w = t.sim.world();
  RequestedVelocity& rv = w.get<RequestedVelocity>(t.man);
  rv.value = {0.0f, 0.05f};
  rv.preferred = {0.0f, 1.3f};
  const glm::vec2 p = t.motion().position;
  const VelocityWalker& vw = w.get<VelocityWalker>(t.man);
  t.sim.step(0.8 * vw.patience);
  EXPECT_EQ(systems::walk_state(w, t.man), WalkState::stationary);
  t.sim.step(3.0);
  const float went = t.motion().position.y - p.y;
  EXPECT_GT(went, 0.5f) << "it set off";
  EXPECT_LT(went, (3.0f + 0.2f * vw.patience) * vw.held_speed + 0.3f) << "slowly";
  EXPECT_LT(t.skate(), 0.02f);
}
