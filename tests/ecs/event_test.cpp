// Tests for ecs/event.hpp: event queues, cursors, and events between scheduled systems.
#include "ecs/event.hpp"

#include <gtest/gtest.h>

#include "ecs/scheduler.hpp"

using namespace simhuman::ecs;

namespace {
struct Ping {
  int n = 0;
};
struct Seen {
  std::vector<int> values;
};
}  // namespace

TEST(Events, CursorReadsEachEventOnceInOrder) {
  Events<Ping> q;
  EventCursor<Ping> a, b;
  q.send({1});
  q.send({2});
  EXPECT_EQ(a.read(q).size(), 2u);
  EXPECT_TRUE(a.read(q).empty()) << "read once";
  q.send({3});
  const auto got = b.read(q);
  ASSERT_EQ(got.size(), 3u) << "cursors are independent";
  EXPECT_EQ(got[0].n, 1);
  EXPECT_EQ(got[2].n, 3);
  EXPECT_EQ(a.unread(q), 1u);
}

TEST(Events, EventsLiveTwoUpdatesThenACursorCountsWhatItMissed) {
  Events<Ping> q;
  EventCursor<Ping> slow;
  q.send({1});
  q.update();
  q.send({2});
  EXPECT_EQ(q.size(), 2u);
  q.update();  // drops {1}
  EXPECT_EQ(q.size(), 1u);
  const auto got = slow.read(q);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].n, 2);
  EXPECT_EQ(slow.missed(), 1u);
  q.clear();
  EXPECT_TRUE(slow.read(q).empty());
}

TEST(Events, ReaderSeesEventsFromLaterAndEarlierSystemsExactlyOnce) {
  for (unsigned threads : {1u, 2u}) {
    World w;
    Scheduler s({.threads = threads});
    s.add_event<Ping>(w);
    w.emplace_resource<Seen>();
    // The reader runs before the writer in Update: it sees last frame's events.
    s.add("read", Stage::Update,
          [](EventReader<Ping> in, Res<Seen> seen) { in.each([&](const Ping& p) { seen->values.push_back(p.n); }); });
    s.add("write", Stage::Update, [](EventWriter<Ping> out, Local<int> n) { out.send({++*n}); }).after("read");
    // A second reader after the writer, in a later stage: sees this frame's.
    s.add("late", Stage::Render,
          [](EventReader<Ping> in, Local<int> count) { *count += static_cast<int>(in.read().size()); });
    for (int i = 0; i < 5; ++i) s.frame(w, 1.0 / 60);
    EXPECT_EQ(w.resource<Seen>().values, (std::vector<int>{1, 2, 3, 4})) << threads << " thread(s)";
    EXPECT_EQ(w.resource<Events<Ping>>().next_id(), 5u);
  }
}

TEST(Events, UnregisteredEventsAreAClearError) {
  World w;
  Scheduler s({.threads = 1});
  s.add("write", Stage::Update, [](EventWriter<Ping> out) { out.send({1}); });
  try {
    s.frame(w, 0.01);
    FAIL() << "expected an error";
  } catch (const SystemError& e) {
    EXPECT_EQ(e.system(), "write");
    EXPECT_NE(std::string(e.what()).find("not registered"), std::string::npos) << e.what();
  }
}

TEST(Events, WritersOfOneTypeConflictReadersDoNot) {
  World w;
  Scheduler s({.threads = 1});
  s.add_event<Ping>(w);
  s.add("w1", Stage::Update, [](EventWriter<Ping>) {});
  s.add("w2", Stage::Update, [](EventWriter<Ping>) {});
  s.add("r1", Stage::Update, [](EventReader<Ping>) {}).after("w1").after("w2");
  s.add("r2", Stage::Update, [](EventReader<Ping>) {}).after("w1").after("w2");
  s.build();
  ASSERT_EQ(s.ambiguities().size(), 1u);
  EXPECT_EQ(s.ambiguities()[0].first, "w1");
  EXPECT_EQ(s.ambiguities()[0].second, "w2");
}
