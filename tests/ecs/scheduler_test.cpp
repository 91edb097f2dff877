// Tests for ecs/scheduler.hpp and ecs/system.hpp: ordering, conflict detection and
// serialisation, parallel determinism, the fixed-step accumulator, access checks,
// timings.
#include "ecs/scheduler.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <sstream>
#include <thread>

#include "components/motion.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
struct Log {
  std::vector<std::string> calls;
};
struct Counter {
  int value = 0;
};
struct Health {
  float hp = 100;
};

std::size_t index_of(const std::vector<std::string>& v, const std::string& s) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), s) - v.begin());
}
}  // namespace

TEST(Scheduler, ExplicitBeforeAfterDecideOrder) {
  Scheduler s({.threads = 1});
  s.add("c", Stage::Update, [](Res<Log> l) { l->calls.push_back("c"); }).after("b");
  s.add("a", Stage::Update, [](Res<Log> l) { l->calls.push_back("a"); }).before("b");
  s.add("b", Stage::Update, [](Res<Log> l) { l->calls.push_back("b"); });
  s.build();
  EXPECT_EQ(s.order(Stage::Update), (std::vector<std::string>{"a", "b", "c"}));
  World w;
  w.emplace_resource<Log>();
  s.run_stage(w, Stage::Update);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"a", "b", "c"}));
}

TEST(Scheduler, StagesRunInOrderEachFrame) {
  Scheduler s({.threads = 2, .fixed_dt = 0.5});
  s.add("render", Stage::Render, [](Res<Log> l) { l->calls.push_back("render"); });
  s.add("update", Stage::Update, [](Res<Log> l) { l->calls.push_back("update"); });
  s.add("fixed", Stage::FixedUpdate, [](Res<Log> l) { l->calls.push_back("fixed"); });
  s.add("input", Stage::Input, [](Res<Log> l) { l->calls.push_back("input"); });
  World w;
  w.emplace_resource<Log>();
  s.frame(w, 1.0);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"input", "fixed", "fixed", "update", "render"}));
}

TEST(Scheduler, ConflictWithoutOrderIsReportedAndSerialised) {
  Scheduler s({.threads = 2});
  s.add("move", Stage::Update, [](Query<Position, const Velocity>) {});
  s.add("push", Stage::Update, [](Query<Velocity>) {});
  s.add("look", Stage::Update, [](Query<const Position>) {}).after("move");  // ordered: fine
  s.add("heal", Stage::Update, [](Query<Health>) {});                        // no conflict
  s.build();
  ASSERT_EQ(s.ambiguities().size(), 1u);
  EXPECT_EQ(s.ambiguities()[0].first, "move");
  EXPECT_EQ(s.ambiguities()[0].second, "push");
  ASSERT_EQ(s.ambiguities()[0].on.size(), 1u);
  EXPECT_NE(s.ambiguities()[0].on[0].find("Velocity"), std::string::npos);
  const auto order = s.order(Stage::Update);
  EXPECT_LT(index_of(order, "move"), index_of(order, "push")) << "registration order breaks the tie";
}

TEST(Scheduler, StrictModeRefusesAmbiguity) {
  Scheduler s({.threads = 1, .strict = true});
  s.add("a", Stage::Update, [](Res<Counter>) {});
  s.add("b", Stage::Update, [](Res<const Counter>) {});
  try {
    s.build();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'a' and 'b'"), std::string::npos) << e.what();
  }
}

TEST(Scheduler, ReadersDoNotConflict) {
  Scheduler s({.threads = 2, .strict = true});
  s.add("a", Stage::Update, [](Query<const Position>, Res<const Counter>) {});
  s.add("b", Stage::Update, [](Query<const Position>, Res<const Counter>) {});
  EXPECT_NO_THROW(s.build());
  EXPECT_TRUE(s.ambiguities().empty());
}

TEST(Scheduler, BadGraphsAreErrors) {
  {
    Scheduler s;
    s.add("a", Stage::Update, [] {}).after("b");
    s.add("b", Stage::Update, [] {}).after("a");
    EXPECT_THROW(s.build(), Error);
  }
  {
    Scheduler s;
    s.add("a", Stage::Update, [] {}).after("nobody");
    EXPECT_THROW(s.build(), Error);
  }
  {
    Scheduler s;
    s.add("a", Stage::Update, [] {});
    EXPECT_THROW(s.add("a", Stage::Render, [] {}), Error);
  }
  {
    Scheduler s;
    s.add("late", Stage::Render, [] {}).before("early");
    s.add("early", Stage::Input, [] {});
    EXPECT_THROW(s.build(), Error) << "a render system cannot run before an input system";
  }
  EXPECT_THROW(Scheduler({.fixed_dt = 0}), Error);
}

TEST(Scheduler, ExclusiveSystemConflictsWithEverything) {
  Scheduler s({.threads = 2});
  s.add("a", Stage::Update, [](Query<const Position>) {});
  s.add("spawner", Stage::Update, [](World& w) { w.create(Position{}); });
  s.build();
  ASSERT_EQ(s.ambiguities().size(), 1u);
  World w;
  s.run_stage(w, Stage::Update);
  EXPECT_EQ(w.size(), 1u);
}

// Conflicting systems must never overlap, whatever the thread count: each marks the
// shared component as in use and fails the test if someone else already holds it.
TEST(Scheduler, ConflictingSystemsNeverRunAtOnce) {
  std::atomic<int> writers{0};
  std::atomic<int> overlaps{0};
  auto writer = [&](Query<Position> q) {
    if (writers.fetch_add(1) != 0) ++overlaps;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    q.each([](Position& p) { p.x += 1; });
    writers.fetch_sub(1);
  };
  Scheduler s({.threads = 4});
  s.add("w1", Stage::Update, writer);
  s.add("w2", Stage::Update, writer);
  s.add("w3", Stage::Update, writer);
  World w;
  const Entity e = w.create(Position{});
  for (int i = 0; i < 20; ++i) s.frame(w, 0.0);
  EXPECT_EQ(overlaps.load(), 0);
  EXPECT_EQ(s.ambiguities().size(), 3u);
  EXPECT_EQ(w.get<Position>(e).x, 60);
}

// The control for the test above: systems that do not conflict do run at the same
// time when the pool has more than one thread (so the detector can see overlap).
TEST(Scheduler, IndependentSystemsRunInParallel) {
  std::atomic<int> started{0};
  std::atomic<bool> saw_both{false};
  auto sys = [&]() {
    started.fetch_add(1);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (started.load() < 2 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
    if (started.load() >= 2) saw_both = true;
  };
  Scheduler s({.threads = 2});
  s.add("x", Stage::Update, [&](Query<Position>) { sys(); });
  s.add("y", Stage::Update, [&](Query<Velocity>) { sys(); });
  World w;
  s.frame(w, 0.0);
  EXPECT_TRUE(saw_both.load());
}

namespace {
struct Ball {
  float age = 0;
};
struct SpawnCount {
  int spawned = 0;
  int removed = 0;
};

// A small simulation with parallel queries, resources, random spawning and deferred
// destruction: enough moving parts for thread-count dependence to show if it existed.
std::uint64_t run_sim(unsigned threads, int frames) {
  Scheduler s({.threads = threads, .fixed_dt = 1.0 / 60});
  s.add("spawn", Stage::FixedUpdate, [](Res<Rng> rng, Res<SpawnCount> sc, Commands cmd) {
    for (int i = 0; i < 20; ++i) {
      const Entity e = cmd->spawn();
      cmd->add(e, Position{float(rng->uniform(-5, 5)), float(rng->uniform(0, 3)), float(rng->uniform(-5, 5))});
      cmd->add(e, Velocity{float(rng->normal(0, 2)), float(rng->uniform(0, 4)), float(rng->normal(0, 2))});
      cmd->add(e, Ball{});
      ++sc->spawned;
    }
  });
  s.add("gravity", Stage::FixedUpdate, [](Query<Velocity> q, Res<const Time> t) {
    q.par_each([dt = float(t->dt)](Velocity& v) { v.y -= 9.81f * dt; }, 64);
  });
  s.add("integrate", Stage::FixedUpdate, [](Query<Position, const Velocity> q, Res<const Time> t) {
     q.par_each(
         [dt = float(t->dt)](Position& p, const Velocity& v) {
           p.x += v.x * dt;
           p.y += v.y * dt;
           p.z += v.z * dt;
         },
         64);
   }).after("gravity");
  s.add("bounce", Stage::FixedUpdate, [](Query<Position, Velocity> q) {
     q.par_each(
         [](Position& p, Velocity& v) {
           if (p.y < 0) {
             p.y = -p.y;
             v.y = -0.8f * v.y;
           }
         },
         64);
   }).after("integrate");
  s.add("age", Stage::FixedUpdate,
        [](Query<Ball> q, Res<const Time> t) { q.par_each([dt = float(t->dt)](Ball& b) { b.age += dt; }, 64); });
  s.add("expire", Stage::FixedUpdate, [](Query<const Ball> q, Res<SpawnCount> sc, Commands cmd) {
     q.each([&](Entity e, const Ball& b) {
       if (b.age > 1.5f) {
         cmd->destroy(e);
         ++sc->removed;
       }
     });
   }).after("age");
  World w;
  w.emplace_resource<Rng>(2026u);
  w.emplace_resource<SpawnCount>();
  // Irregular frame times exercise the accumulator identically in both runs.
  for (int f = 0; f < frames; ++f) s.frame(w, (f % 3 == 0) ? 1.0 / 30 : 1.0 / 90);
  return w.hash<Position, Velocity, Ball>() ^ (std::uint64_t(w.resource<SpawnCount>().removed) << 40);
}
}  // namespace

TEST(Scheduler, OneAndManyThreadsEndInTheSameState) {
  const std::uint64_t one = run_sim(1, 120);
  EXPECT_EQ(run_sim(2, 120), one);
  EXPECT_EQ(run_sim(4, 120), one);
  EXPECT_NE(run_sim(1, 119), one) << "the hash does see the state";
}

TEST(Scheduler, FixedStepIsIndependentOfFrameRate) {
  auto steps_after = [](double frame_dt, int frames) {
    Scheduler s({.threads = 1, .fixed_dt = 1.0 / 60});
    s.add("tick", Stage::FixedUpdate, [](Res<Counter> c) { ++c->value; });
    World w;
    w.emplace_resource<Counter>();
    for (int i = 0; i < frames; ++i) s.frame(w, frame_dt);
    EXPECT_EQ(w.resource<Time>().fixed_tick, std::uint64_t(w.resource<Counter>().value));
    return w.resource<Counter>().value;
  };
  EXPECT_EQ(steps_after(1.0 / 120, 240), 120);
  EXPECT_EQ(steps_after(1.0 / 60, 120), 120);
  EXPECT_EQ(steps_after(1.0 / 30, 60), 120);
  EXPECT_EQ(steps_after(1.0 / 144, 288), 120);
}

TEST(Scheduler, CatchUpIsCappedAndReportsDroppedSteps) {
  Scheduler s({.threads = 1, .fixed_dt = 0.01, .max_fixed_steps = 5});
  s.add("tick", Stage::FixedUpdate, [](Res<Counter> c) { ++c->value; });
  World w;
  w.emplace_resource<Counter>();
  const FrameReport r = s.frame(w, 0.125);  // 12.5 steps of work
  EXPECT_EQ(r.fixed_steps, 5);
  EXPECT_EQ(r.dropped_steps, 7);
  EXPECT_NEAR(r.alpha, 0.5, 1e-9);
  EXPECT_EQ(w.resource<Counter>().value, 5);
  const FrameReport r2 = s.frame(w, 0.005);  // the half step left over plus a half
  EXPECT_EQ(r2.fixed_steps, 1);
  EXPECT_THROW(s.frame(w, -1), Error);
  EXPECT_THROW(s.frame(w, std::nan("")), Error);
}

TEST(Scheduler, TimeResourceCarriesStageDt) {
  Scheduler s({.threads = 1, .fixed_dt = 0.02});
  std::vector<double> fixed_dts, update_dts;
  s.add("f", Stage::FixedUpdate, [&](Res<const Time> t) { fixed_dts.push_back(t->dt); });
  s.add("u", Stage::Update, [&](Res<const Time> t) { update_dts.push_back(t->dt); });
  World w;
  s.frame(w, 0.05);
  EXPECT_EQ(fixed_dts, (std::vector<double>{0.02, 0.02}));
  EXPECT_EQ(update_dts, (std::vector<double>{0.05}));
  EXPECT_DOUBLE_EQ(w.resource<Time>().elapsed, 0.05);
  EXPECT_DOUBLE_EQ(w.resource<Time>().sim_time, 0.04);
}

TEST(Scheduler, HandDeclaredAccessIsChecked) {
  Scheduler s({.threads = 1});
  s.add("declared", Stage::Update,
        [](SystemContext& c) {
          c.query<Position>().each([](Position& p) { p.x = 5; });
          (void)c.resource<const Counter>();
        })
      .writes<Position>()
      .reads_resource<Counter>();
  s.add("sneaky", Stage::Render, [](SystemContext& c) {
     c.query<Velocity>().each([](Velocity&) {});
   }).reads<Velocity>();
  World w;
  w.emplace_resource<Counter>();
  const Entity e = w.create(Position{}, Velocity{});
  s.run_stage(w, Stage::Update);
  EXPECT_EQ(w.get<Position>(e).x, 5);
  try {
    s.run_stage(w, Stage::Render);
    FAIL() << "writing an undeclared component must throw";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("sneaky"), std::string::npos) << err.what();
  }
}

TEST(Scheduler, CommandsApplyAtEndOfStageInSystemOrder) {
  Scheduler s({.threads = 2});
  s.add("first", Stage::Update, [](Commands c) { c->add(c->spawn(), Counter{1}); });
  s.add("second", Stage::Update, [](Commands c) { c->add(c->spawn(), Counter{2}); }).after("first");
  s.add("observer", Stage::Update,
        [](Query<const Counter> q, Res<Log> log) { log->calls.push_back(std::to_string(q.count())); });
  World w;
  w.emplace_resource<Log>();
  s.run_stage(w, Stage::Update);
  s.run_stage(w, Stage::Update);
  EXPECT_EQ(w.resource<Log>().calls, (std::vector<std::string>{"0", "2"})) << "applied after the stage, not during";
  std::vector<int> values;
  w.each<const Counter>([&](const Counter& c) { values.push_back(c.value); });
  EXPECT_EQ(values, (std::vector<int>{1, 2, 1, 2}));
}

TEST(Scheduler, ExceptionInSystemPropagatesAndDropsPendingCommands) {
  Scheduler s({.threads = 2});
  s.add("ok", Stage::Update, [](Commands c) { c->spawn(); });
  s.add("bad", Stage::Update, [](Query<Position>) { throw std::runtime_error("boom"); });
  World w;
  EXPECT_THROW(s.run_stage(w, Stage::Update), std::runtime_error);
  EXPECT_EQ(w.size(), 0u);
  EXPECT_NO_THROW(s.run_stage(w, Stage::Render));
}

TEST(Scheduler, TimingsAreKeptAndPrintable) {
  Scheduler s({.threads = 1});
  s.add("slowish", Stage::Update, [] { std::this_thread::sleep_for(std::chrono::milliseconds(1)); });
  World w;
  for (int i = 0; i < 3; ++i) s.frame(w, 0.01);
  EXPECT_EQ(s.stats("slowish").calls, 3u);
  EXPECT_GE(s.stats("slowish").total_ns, 3'000'000u);
  std::ostringstream os;
  s.print_timings(os);
  EXPECT_NE(os.str().find("slowish"), std::string::npos);
  EXPECT_NE(os.str().find("update"), std::string::npos);
  EXPECT_THROW(s.stats("nope"), Error);
}
