// Tests for systems/integrate.hpp: the Euler position step, direct and scheduled.
#include "systems/integrate.hpp"

#include <gtest/gtest.h>

#include "ecs/scheduler.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

TEST(Integrate, MovesByVelocityTimesDt) {
  World w;
  const Entity a = w.create(Position{1, 2, 3}, Velocity{1, -2, 0.5f});
  const Entity still = w.create(Position{5, 5, 5});
  ThreadPool pool(2);
  systems::integrate_positions(Query<Position, const Velocity>(w, &pool), 0.5f);
  EXPECT_EQ(w.get<Position>(a), (Position{1.5f, 1.0f, 3.25f}));
  EXPECT_EQ(w.get<Position>(still), (Position{5, 5, 5})) << "no velocity, no motion";
}

TEST(Integrate, ScheduledSystemUsesFixedStep) {
  World w;
  const Entity a = w.create(Position{}, Velocity{3, 0, 0});
  Scheduler s({.threads = 2, .fixed_dt = 0.25});
  s.add("integrate", Stage::FixedUpdate, systems::integrate_positions_system);
  s.frame(w, 1.0);  // four fixed steps of 0.25 s
  EXPECT_FLOAT_EQ(w.get<Position>(a).x, 3.0f);
}
