// Tests for ecs/system.hpp: access declared by a system's parameter types, conflict
// rules, and the Query handle's checked random access.
#include "ecs/system.hpp"

#include <gtest/gtest.h>

#include "components/motion.hpp"
#include "ecs/resources.hpp"
#include "ecs/scheduler.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
template <typename F>
Access access_of(F) {
  Access a;
  using Args = typename detail::Signature<F>::Args;
  detail::declare_params<F>(a, static_cast<Args*>(nullptr));
  return a;
}
void free_function(Query<Position, const Velocity>, Res<const Time>, Commands) {}
}  // namespace

TEST(System, ParameterTypesDeclareAccess) {
  const Access a = access_of(&free_function);
  EXPECT_FALSE(a.exclusive);
  EXPECT_TRUE(a.allows(AccessItem::Kind::Component, type_id<Position>(), true));
  EXPECT_TRUE(a.allows(AccessItem::Kind::Component, type_id<Velocity>(), false));
  EXPECT_FALSE(a.allows(AccessItem::Kind::Component, type_id<Velocity>(), true));
  EXPECT_TRUE(a.allows(AccessItem::Kind::Resource, type_id<Time>(), false));
  EXPECT_FALSE(a.allows(AccessItem::Kind::Resource, type_id<Time>(), true));
  EXPECT_FALSE(a.allows(AccessItem::Kind::Resource, type_id<Position>(), false))
      << "components and resources are separate namespaces";
  EXPECT_TRUE(access_of([](World&) {}).exclusive);
}

TEST(System, ConflictRules) {
  const Access writes_pos = access_of([](Query<Position>) {});
  const Access reads_pos = access_of([](Query<const Position>) {});
  const Access reads_pos_too = access_of([](Query<const Position, const Velocity>) {});
  const Access res_rng = access_of([](Res<Rng>) {});
  EXPECT_FALSE(Access::conflicts(writes_pos, reads_pos).empty());
  EXPECT_FALSE(Access::conflicts(writes_pos, writes_pos).empty());
  EXPECT_TRUE(Access::conflicts(reads_pos, reads_pos_too).empty());
  EXPECT_TRUE(Access::conflicts(writes_pos, res_rng).empty());
  EXPECT_FALSE(Access::conflicts(res_rng, res_rng).empty());
  EXPECT_FALSE(Access::conflicts(access_of([](World&) {}), access_of([] {})).empty());
}

TEST(System, QueryGivesCheckedRandomAccessAndParallelEach) {
  World w;
  const Entity a = w.create(Position{1, 0, 0}, Velocity{2, 0, 0});
  for (int i = 0; i < 10000; ++i) w.create(Position{}, Velocity{1, 0, 0});
  ThreadPool pool(2);
  Query<Position, const Velocity> q(w, &pool);
  EXPECT_EQ(q.get<const Velocity>(a).x, 2);
  EXPECT_EQ(q.get<Position>(a).x, 1);
  EXPECT_EQ(q.count(), 10001u);
  q.par_each([](Position& p, const Velocity& v) { p.x += v.x; }, 512);
  EXPECT_EQ(w.get<Position>(a).x, 3);
  float sum = 0;
  w.each<const Position>([&](const Position& p) { sum += p.x; });
  EXPECT_EQ(sum, 3 + 10000);
}
