// Tests for queries (World::each, exclude, count, each_range) and owning groups.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <vector>

#include "components/motion.hpp"
#include "ecs/world.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
struct Frozen {};
struct Tag {
  int v = 0;
};

struct Fixture {
  World w;
  std::vector<Entity> all;
  // 0..9: Position; even: Velocity; multiples of 3: Frozen.
  Fixture() {
    for (int i = 0; i < 10; ++i) {
      const Entity e = w.create(Position{float(i), 0, 0});
      if (i % 2 == 0) w.add<Velocity>(e, 1.f, 0.f, 0.f);
      if (i % 3 == 0) w.add<Frozen>(e);
      all.push_back(e);
    }
  }
  std::set<int> xs_of_position_velocity(bool exclude_frozen) {
    std::set<int> xs;
    auto f = [&](Entity, const Position& p, const Velocity&) { xs.insert(int(p.x)); };
    if (exclude_frozen)
      w.each<const Position, const Velocity>(exclude<Frozen>, f);
    else
      w.each<const Position, const Velocity>(f);
    return xs;
  }
};
}  // namespace

TEST(Query, VisitsExactlyEntitiesWithAllComponents) {
  Fixture f;
  EXPECT_EQ(f.xs_of_position_velocity(false), (std::set<int>{0, 2, 4, 6, 8}));
  EXPECT_EQ(f.w.count<Position>(), 10u);
  EXPECT_EQ((f.w.count<Position, Velocity>()), 5u);
}

TEST(Query, ExcludeSkipsEntitiesWithExcludedComponent) {
  Fixture f;
  EXPECT_EQ(f.xs_of_position_velocity(true), (std::set<int>{2, 4, 8}));
  EXPECT_EQ((f.w.count<Position>(exclude<Frozen, Velocity>)), 3u);  // 1, 5, 7
}

TEST(Query, MissingStorageMatchesNothing) {
  Fixture f;
  int n = 0;
  f.w.each<Position, Tag>([&](Position&, Tag&) { ++n; });
  EXPECT_EQ(n, 0);
  // An excluded type that was never added excludes nothing.
  EXPECT_EQ((f.w.count<Position>(exclude<Tag>)), 10u);
}

TEST(Query, WritesThroughCallbackArePersisted) {
  Fixture f;
  f.w.each<Position, const Velocity>([](Position& p, const Velocity& v) { p.y += v.x * 2; });
  for (int i = 0; i < 10; ++i) EXPECT_EQ(f.w.get<Position>(f.all[i]).y, i % 2 == 0 ? 2.f : 0.f);
}

TEST(Query, OrderIsDenseOrderOfSmallestStorage) {
  World w;
  std::vector<Entity> es;
  for (int i = 0; i < 6; ++i) es.push_back(w.create(Position{float(i), 0, 0}));
  for (int i : {5, 1, 3}) w.add<Velocity>(es[i]);
  std::vector<int> seen;
  w.each<const Position, const Velocity>([&](const Position& p, const Velocity&) { seen.push_back(int(p.x)); });
  EXPECT_EQ(seen, (std::vector<int>{5, 1, 3})) << "Velocity is smaller, so its insertion order drives";
  w.remove<Velocity>(es[5]);  // 3 moves into the hole
  seen.clear();
  w.each<const Position, const Velocity>([&](const Position& p, const Velocity&) { seen.push_back(int(p.x)); });
  EXPECT_EQ(seen, (std::vector<int>{3, 1}));
}

TEST(Query, EachRangeSplitsWithoutOverlapOrGap) {
  Fixture f;
  const std::size_t n = f.w.query_extent<Position, Velocity>();
  std::multiset<int> xs;
  auto fn = [&](const Position& p, const Velocity&) { xs.insert(int(p.x)); };
  for (std::size_t b = 0; b < n; b += 2) f.w.each_range<const Position, const Velocity>(Exclude<>{}, fn, b, b + 2);
  EXPECT_EQ(xs, (std::multiset<int>{0, 2, 4, 6, 8}));
}

TEST(Group, PacksMatchingEntitiesAtTheFront) {
  Fixture f;
  Group& g = f.w.group<Position, Velocity>();
  EXPECT_EQ(g.size, 5u);
  const auto& ps = f.w.storage<Position>();
  const auto& vs = f.w.storage<Velocity>();
  for (std::uint32_t i = 0; i < g.size; ++i) {
    EXPECT_EQ(ps.entities()[i], vs.entities()[i]) << "same order in both storages at " << i;
    EXPECT_EQ(int(ps.at(i).x) % 2, 0);
  }
  EXPECT_EQ(f.xs_of_position_velocity(false), (std::set<int>{0, 2, 4, 6, 8}));
  EXPECT_EQ(f.xs_of_position_velocity(true), (std::set<int>{2, 4, 8}));
}

TEST(Group, StaysPackedThroughAddsRemovesAndDestroys) {
  Fixture f;
  Group& g = f.w.group<Position, Velocity>();
  f.w.add<Velocity>(f.all[1]);
  EXPECT_EQ(g.size, 6u);
  f.w.remove<Velocity>(f.all[0]);
  EXPECT_EQ(g.size, 5u);
  f.w.destroy(f.all[4]);
  EXPECT_EQ(g.size, 4u);
  f.w.remove<Position>(f.all[8]);
  EXPECT_EQ(g.size, 3u);
  const Entity fresh = f.w.create(Position{42, 0, 0}, Velocity{});
  EXPECT_EQ(g.size, 4u);
  EXPECT_EQ(f.xs_of_position_velocity(false), (std::set<int>{1, 2, 6, 42}));
  const auto& ps = f.w.storage<Position>();
  const auto& vs = f.w.storage<Velocity>();
  for (std::uint32_t i = 0; i < g.size; ++i) EXPECT_EQ(ps.entities()[i], vs.entities()[i]);
  for (std::uint32_t i = g.size; i < vs.size(); ++i) EXPECT_FALSE(ps.contains(vs.entities()[i]));
  EXPECT_EQ(f.w.get<Position>(fresh).x, 42);
}

TEST(Group, TypeCanBelongToOneGroupOnly) {
  World w;
  w.group<Position, Velocity>();
  EXPECT_NO_THROW((w.group<Velocity, Position>())) << "the same group again is fine";
  EXPECT_THROW((w.group<Position, Tag>()), Error);
}

TEST(Group, RandomChurnMatchesAReferenceModel) {
  World w;
  w.group<Position, Velocity>();
  std::vector<Entity> es;
  for (int i = 0; i < 200; ++i) es.push_back(w.create(Position{float(i), 0, 0}));
  std::uint32_t x = 99;
  for (int step = 0; step < 5000; ++step) {
    x = x * 1664525u + 1013904223u;
    const Entity e = es[(x >> 8) % es.size()];
    switch ((x >> 20) % 3) {
      case 0:
        if (!w.has<Velocity>(e)) w.add<Velocity>(e);
        break;
      case 1:
        w.remove<Velocity>(e);
        break;
      case 2:
        if (w.has<Position>(e))
          w.remove<Position>(e);
        else
          w.add<Position>(e, float(e.index), 0.f, 0.f);
        break;
    }
  }
  std::set<std::uint32_t> expect, got;
  for (Entity e : es)
    if (w.has<Position>(e) && w.has<Velocity>(e)) expect.insert(e.index);
  w.each<const Position, const Velocity>([&](Entity e, const Position& p, const Velocity&) {
    EXPECT_EQ(p.x, float(e.index));
    got.insert(e.index);
  });
  EXPECT_EQ(got, expect);
}

TEST(View, RangeForVisitsTheSameEntitiesAsEach) {
  Fixture f;
  std::set<int> xs;
  for (auto [e, p, v] : f.w.view<Position, const Velocity>()) {
    EXPECT_TRUE(f.w.alive(e));
    p.z = 7;  // writable through the view
    xs.insert(int(p.x));
    static_assert(std::is_same_v<decltype(v), const Velocity&>);
  }
  EXPECT_EQ(xs, f.xs_of_position_velocity(false));
  EXPECT_EQ(f.w.get<Position>(f.all[2]).z, 7);
  EXPECT_EQ(f.w.get<Position>(f.all[1]).z, 0);
  {
    auto v = f.w.view<Position>();
    EXPECT_THROW(f.w.create(), Error) << "structural changes wait until the view is gone";
  }
  EXPECT_NO_THROW(f.w.create());
  int n = 0;
  for (auto [e, t] : f.w.view<Tag>()) {
    (void)e;
    (void)t;
    ++n;
  }
  EXPECT_EQ(n, 0);
}
