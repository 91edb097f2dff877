// Tests for the hierarchy part of ecs/world.hpp: parent links, cycles, ordering in
// which every parent comes before its children, destroying subtrees.
#include <gtest/gtest.h>

#include <map>

#include "components/motion.hpp"
#include "ecs/world.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
// Checks that every entity in the order appears after its parent.
void expect_parents_first(const World& w) {
  std::map<Entity, std::size_t> at;
  const auto& order = w.hierarchy_order();
  for (std::size_t i = 0; i < order.size(); ++i) at[order[i]] = i;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Entity p = w.parent(order[i]);
    if (p.is_null()) continue;
    ASSERT_TRUE(at.count(p));
    EXPECT_LT(at[p], i);
  }
}
}  // namespace

TEST(Hierarchy, ParentsComeBeforeChildrenWhateverTheCreationOrder) {
  World w;
  // Create children before parents, as a loader might.
  const Entity hand = w.create(), forearm = w.create(), shoulder = w.create(), chest = w.create(), hip = w.create();
  w.set_parent(hand, forearm);
  w.set_parent(forearm, shoulder);
  w.set_parent(shoulder, chest);
  w.set_parent(chest, hip);
  const auto& order = w.hierarchy_order();
  EXPECT_EQ(order, (std::vector<Entity>{hip, chest, shoulder, forearm, hand}));
  expect_parents_first(w);
}

TEST(Hierarchy, ManySmallTreesAreEachOrdered) {
  World w;
  std::vector<Entity> roots;
  for (int t = 0; t < 300; ++t) {
    const Entity root = w.create();
    roots.push_back(root);
    Entity prev = root;
    for (int j = 0; j < 19; ++j) {
      const Entity e = w.create();
      w.set_parent(e, j % 4 == 0 ? root : prev);  // a bushy tree of 20 joints
      prev = e;
    }
  }
  EXPECT_EQ(w.hierarchy_order().size(), 300u * 20u);
  expect_parents_first(w);
}

TEST(Hierarchy, ReparentingAndDetachUpdateOrder) {
  World w;
  const Entity a = w.create(), b = w.create(), c = w.create();
  w.set_parent(c, b);
  w.set_parent(b, a);
  EXPECT_EQ(w.children(a).size(), 1u);
  w.set_parent(c, a);  // move c up
  EXPECT_EQ(w.parent(c), a);
  EXPECT_TRUE(w.children(b).empty());
  EXPECT_EQ(w.children(a).size(), 2u);
  expect_parents_first(w);
  w.set_parent(c, null_entity);
  EXPECT_EQ(w.parent(c), null_entity);
  EXPECT_EQ(w.hierarchy_order(), (std::vector<Entity>{a, b}));
}

TEST(Hierarchy, CyclesAndSelfParentingAreRefused) {
  World w;
  const Entity a = w.create(), b = w.create(), c = w.create();
  w.set_parent(b, a);
  w.set_parent(c, b);
  EXPECT_THROW(w.set_parent(a, c), Error);
  EXPECT_THROW(w.set_parent(a, a), Error);
  const Entity dead = w.create();
  w.destroy(dead);
  EXPECT_THROW(w.set_parent(a, dead), Error);
  EXPECT_THROW(w.set_parent(dead, a), Error);
  EXPECT_EQ(w.parent(a), null_entity) << "failed calls change nothing";
}

TEST(Hierarchy, DestroyingAChildLeavesTheParentWithoutIt) {
  World w;
  const Entity a = w.create(), b = w.create(), c = w.create();
  w.set_parent(b, a);
  w.set_parent(c, b);
  w.destroy(b);
  EXPECT_FALSE(w.alive(c)) << "c went with b";
  EXPECT_TRUE(w.children(a).empty());
  EXPECT_FALSE(w.has<Children>(a));
  EXPECT_TRUE(w.hierarchy_order().empty()) << "a is now an unlinked singleton";
}

TEST(Hierarchy, EachInHierarchyPropagatesParentToChild) {
  World w;
  // A chain where each local offset adds to the parent's accumulated position.
  std::vector<Entity> chain;
  for (int i = 0; i < 5; ++i) chain.push_back(w.create(Position{1, 0, 0}, Velocity{}));
  for (int i = 4; i > 0; --i) w.set_parent(chain[i], chain[i - 1]);
  w.each_in_hierarchy<const Position, Velocity>([&](Entity, Entity parent, const Position& local, Velocity& world) {
    const float base = parent.is_null() ? 0.f : w.get<Velocity>(parent).x;
    world.x = base + local.x;
  });
  for (int i = 0; i < 5; ++i) EXPECT_EQ(w.get<Velocity>(chain[i]).x, float(i + 1));
}
