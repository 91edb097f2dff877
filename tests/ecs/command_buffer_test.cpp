// Tests for ecs/command_buffer.hpp: deferred spawn/destroy/add/remove/set_parent.
#include "ecs/command_buffer.hpp"

#include <gtest/gtest.h>

#include <string>

#include "components/motion.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

TEST(CommandBuffer, RecordsDuringIterationAppliesAfter) {
  World w;
  for (int i = 0; i < 5; ++i) w.create(Position{float(i), 0, 0});
  CommandBuffer cmd;
  w.each<const Position>([&](Entity e, const Position& p) {
    if (int(p.x) % 2 == 0)
      cmd.destroy(e);
    else
      cmd.add(e, Velocity{p.x, 0, 0});
    const Entity child = cmd.spawn();
    cmd.add(child, Position{p.x + 100, 0, 0});
  });
  EXPECT_EQ(w.size(), 5u) << "nothing happens before apply";
  EXPECT_EQ(cmd.size(), 15u);
  cmd.apply(w);
  EXPECT_TRUE(cmd.empty());
  EXPECT_EQ(w.size(), 2u + 5u);
  EXPECT_EQ(w.count<Velocity>(), 2u);
  std::multiset<int> xs;
  w.each<const Position>([&](const Position& p) { xs.insert(int(p.x)); });
  EXPECT_EQ(xs, (std::multiset<int>{1, 3, 100, 101, 102, 103, 104}));
}

TEST(CommandBuffer, PlaceholdersResolveInParentLinks) {
  World w;
  CommandBuffer cmd;
  const Entity root = cmd.spawn();
  const Entity kid = cmd.spawn();
  EXPECT_TRUE(CommandBuffer::is_placeholder(root));
  EXPECT_FALSE(w.alive(root));
  cmd.add(root, Position{1, 0, 0});
  cmd.add(kid, Position{2, 0, 0});
  cmd.set_parent(kid, root);
  cmd.apply(w);
  ASSERT_EQ(w.hierarchy_order().size(), 2u);
  const Entity r = w.hierarchy_order()[0], k = w.hierarchy_order()[1];
  EXPECT_EQ(w.get<Position>(r).x, 1);
  EXPECT_EQ(w.get<Position>(k).x, 2);
  EXPECT_EQ(w.parent(k), r);
}

TEST(CommandBuffer, CommandsOnDeadEntitiesAreSkippedAndCounted) {
  World w;
  const Entity e = w.create(Position{});
  CommandBuffer cmd;
  cmd.destroy(e);
  cmd.destroy(e);  // a second system destroying the same entity
  cmd.add(e, Velocity{});
  cmd.remove<Position>(e);
  cmd.apply(w);
  EXPECT_FALSE(w.alive(e));
  EXPECT_EQ(cmd.skipped(), 3u);
  EXPECT_EQ(w.size(), 0u);
}

TEST(CommandBuffer, AddReplacesAndRemoveOfAbsentIsNoOp) {
  World w;
  const Entity e = w.create(Position{1, 1, 1});
  CommandBuffer cmd;
  cmd.add(e, Position{2, 2, 2});
  cmd.remove<Velocity>(e);
  cmd.apply(w);
  EXPECT_EQ(w.get<Position>(e).x, 2);
  EXPECT_EQ(cmd.skipped(), 0u);
}

TEST(CommandBuffer, ManyCommandsSpanBlocksAndNonTrivialPayloads) {
  World w;
  CommandBuffer cmd;
  struct Label {
    std::string text;
  };
  for (int i = 0; i < 5000; ++i) {
    const Entity e = cmd.spawn();
    cmd.add(e, Label{"entity number " + std::to_string(i) + " with a long enough name to allocate"});
  }
  cmd.apply(w);
  EXPECT_EQ(w.count<Label>(), 5000u);
  // Reuse after apply, then drop without applying: nothing leaks (ASan checks).
  for (int i = 0; i < 100; ++i) cmd.add(cmd.spawn(), Label{std::string(100, 'x')});
  cmd.clear();
  EXPECT_TRUE(cmd.empty());
}

TEST(CommandBuffer, DestroyRecursiveRemovesDescendants) {
  World w;
  const Entity a = w.create(), b = w.create(), c = w.create(), other = w.create();
  w.set_parent(b, a);
  w.set_parent(c, b);
  CommandBuffer cmd;
  cmd.destroy_recursive(a);
  cmd.apply(w);
  EXPECT_FALSE(w.alive(a));
  EXPECT_FALSE(w.alive(b));
  EXPECT_FALSE(w.alive(c));
  EXPECT_TRUE(w.alive(other));
  EXPECT_TRUE(w.hierarchy_order().empty());
}
