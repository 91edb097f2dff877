// Tests for the query terms of ecs/world.hpp and ecs/system.hpp (With, Without,
// Opt), queries and views on a const World, and copies of a View.
#include <gtest/gtest.h>

#include <vector>

#include "components/motion.hpp"
#include "ecs/system.hpp"
#include "ecs/world.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
struct Tag {};
struct Mass {
  float kg = 1;
};

// Three entities: a (Position, Velocity, Tag), b (Position, Mass), c (Position, Velocity).
struct Fixture {
  World w;
  Entity a, b, c;
  Fixture() {
    a = w.create(Position{1, 0, 0}, Velocity{1, 0, 0}, Tag{});
    b = w.create(Position{2, 0, 0}, Mass{5});
    c = w.create(Position{3, 0, 0}, Velocity{3, 0, 0});
  }
};
}  // namespace

TEST(QueryTerms, WithFiltersWithoutPassingTheComponent) {
  Fixture f;
  std::vector<float> xs;
  f.w.each<const Position, With<Tag>>([&](const Position& p) { xs.push_back(p.x); });
  EXPECT_EQ(xs, std::vector<float>{1});
}

TEST(QueryTerms, WithoutSkipsEntitiesThatHaveIt) {
  Fixture f;
  std::vector<Entity> seen;
  f.w.each<const Position, Without<Velocity>>([&](Entity e, const Position&) { seen.push_back(e); });
  EXPECT_EQ(seen, std::vector<Entity>{f.b});
  // A type nobody has excludes nothing.
  EXPECT_EQ((f.w.count<const Position, Without<int>>()), 3u);
}

TEST(QueryTerms, OptGivesAPointerOrNull) {
  Fixture f;
  std::vector<float> masses;
  f.w.each<Position, Opt<const Mass>>([&](Position& p, const Mass* m) {
    masses.push_back(m ? m->kg : -1.0f);
    p.y = 7;  // Position is written
  });
  EXPECT_EQ(masses, (std::vector<float>{-1, 5, -1}));
  EXPECT_EQ(f.w.get<Position>(f.c).y, 7);
  // A writable optional.
  f.w.each<const Position, Opt<Velocity>>([](const Position&, Velocity* v) {
    if (v) v->x *= 2;
  });
  EXPECT_EQ(f.w.get<Velocity>(f.c).x, 6);
  // An optional type no entity has: every pointer is null, every entity still visited.
  int n = 0;
  f.w.each<const Position, Opt<const int>>([&](const Position&, const int* p) { n += p == nullptr; });
  EXPECT_EQ(n, 3);
}

TEST(QueryTerms, MixedTermsInAnOwningGroup) {
  Fixture f;
  f.w.group<Position, Velocity>();
  std::vector<float> xs;
  f.w.each<const Position, const Velocity, Without<Tag>, Opt<const Mass>>(
      [&](const Position& p, const Velocity& v, const Mass* m) {
        EXPECT_EQ(m, nullptr);
        xs.push_back(p.x + v.x);
      });
  EXPECT_EQ(xs, std::vector<float>{6});
}

TEST(QueryTerms, AMissingRequiredStorageMatchesNothing) {
  Fixture f;
  int n = 0;
  f.w.each<const Position, With<int>>([&](const Position&) { ++n; });
  EXPECT_EQ(n, 0);
}

TEST(QueryTerms, QueryHandleDeclaresOnlyDataTerms) {
  Access a;
  Query<Position, const Velocity, With<Tag>, Without<Mass>, Opt<const int>>::declare(a);
  ASSERT_EQ(a.items.size(), 3u) << "With and Without declare no access";
  EXPECT_TRUE(a.allows(AccessItem::Kind::Component, type_id<Position>(), true));
  EXPECT_FALSE(a.allows(AccessItem::Kind::Component, type_id<Velocity>(), true));
  EXPECT_FALSE(a.allows(AccessItem::Kind::Component, type_id<Tag>(), false));
  EXPECT_TRUE(a.allows(AccessItem::Kind::Component, type_id<int>(), false));
}

TEST(QueryTerms, ParEachWithTermsVisitsEveryMatchOnce) {
  World w;
  ThreadPool pool(2);
  for (int i = 0; i < 10000; ++i) {
    const Entity e = w.create(Position{float(i), 0, 0});
    if (i % 3 == 0) w.add<Tag>(e);
    if (i % 2 == 0) w.add<Velocity>(e, Velocity{1, 0, 0});
  }
  Query<Position, Without<Tag>, Opt<const Velocity>> q(w, &pool);
  q.par_each([](Position& p, const Velocity* v) { p.y = v ? 2.0f : 1.0f; }, 256);
  int ones = 0, twos = 0, zeros = 0;
  w.each<const Position>([&](const Position& p) { (p.y == 1 ? ones : p.y == 2 ? twos : zeros)++; });
  EXPECT_EQ(zeros, 3334);  // multiples of 3 are tagged
  EXPECT_EQ(twos, 3333);   // untagged evens
  EXPECT_EQ(ones, 3333);
}

TEST(ConstWorld, QueriesAndViewsReadThroughAConstWorld) {
  Fixture f;
  const World& cw = f.w;
  float sum = 0;
  cw.each<const Position, Opt<const Velocity>>(
      [&](const Position& p, const Velocity* v) { sum += p.x + (v ? v->x : 0); });
  EXPECT_EQ(sum, 1 + 1 + 2 + 3 + 3);
  EXPECT_EQ((cw.count<const Position, With<Velocity>>()), 2u);
  int n = 0;
  for (auto [e, p] : cw.view<const Position>()) n += p.x > 0;
  EXPECT_EQ(n, 3);
  const Query<const Position, Without<Mass>> q(cw);
  EXPECT_EQ(q.count(), 2u);
}

TEST(View, ACopiedViewReleasesItsGuardOnce) {
  Fixture f;
  {
    auto v = f.w.view<Position>();
    auto copy = v;  // NOLINT(performance-unnecessary-copy-initialization): the copy is the test
    int n = 0;
    for (auto [e, p] : copy) n += p.x > 0;
    EXPECT_EQ(n, 3);
    EXPECT_THROW(f.w.create(), Error) << "structural changes are refused while either is alive";
  }
  // Both are gone: the world accepts structural changes again.
  EXPECT_NO_THROW(f.w.create(Position{}));
  EXPECT_NO_THROW(f.w.destroy(f.a));
}
