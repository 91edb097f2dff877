// Tests for World::on_add / on_remove and for destroy taking the whole subtree.
#include <gtest/gtest.h>

#include "components/motion.hpp"
#include "ecs/command_buffer.hpp"
#include "ecs/world.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
struct Owner {
  std::vector<Entity> parts;
};
}  // namespace

TEST(Hooks, AddAndRemoveHooksSeeTheComponent) {
  World w;
  std::vector<std::string> log;
  w.on_add<Position>([&](World& world, Entity e) { log.push_back("add " + std::to_string(world.get<Position>(e).x)); });
  w.on_remove<Position>(
      [&](World& world, Entity e) { log.push_back("remove " + std::to_string(world.get<Position>(e).x)); });
  const Entity a = w.create(Position{1, 0, 0});
  const Entity b = w.create();
  w.add<Position>(b, Position{2, 0, 0});
  w.set<Position>(b, Position{3, 0, 0});  // a replacement is not an add
  w.remove<Position>(a);
  w.destroy(b);
  w.create(Position{4, 0, 0});
  w.clear();
  EXPECT_EQ(log, (std::vector<std::string>{"add 1.000000", "add 2.000000", "remove 1.000000", "remove 3.000000",
                                           "add 4.000000", "remove 4.000000"}));
}

TEST(Hooks, CommandBuffersRunHooksWhenApplied) {
  World w;
  int added = 0, removed = 0;
  w.on_add<Velocity>([&](World&, Entity) { ++added; });
  w.on_remove<Velocity>([&](World&, Entity) { ++removed; });
  CommandBuffer cmd;
  const Entity e = cmd.spawn();
  cmd.add(e, Velocity{});
  cmd.apply(w);
  EXPECT_EQ(added, 1);
  Entity real = null_entity;
  w.each<const Velocity>([&](Entity x, const Velocity&) { real = x; });
  ASSERT_FALSE(real.is_null());
  cmd.destroy(real);
  cmd.apply(w);
  EXPECT_EQ(removed, 1);
}

TEST(Hooks, ARemoveHookMayDestroyOtherEntities) {
  World w;
  w.on_remove<Owner>([](World& world, Entity e) {
    for (Entity p : world.get<Owner>(e).parts)
      if (world.alive(p)) world.destroy(p);
  });
  const Entity p1 = w.create(Position{}), p2 = w.create(Position{});
  const Entity o = w.create(Owner{{p1, p2}});
  w.destroy(o);
  EXPECT_EQ(w.size(), 0u);
}

TEST(Hierarchy, DestroyTakesTheWholeSubtree) {
  World w;
  const Entity root = w.create(), mid = w.create(), leaf = w.create(), other = w.create();
  w.set_parent(mid, root);
  w.set_parent(leaf, mid);
  w.destroy(mid);
  EXPECT_TRUE(w.alive(root));
  EXPECT_FALSE(w.alive(mid));
  EXPECT_FALSE(w.alive(leaf)) << "no orphan is left behind";
  EXPECT_TRUE(w.children(root).empty());
  EXPECT_TRUE(w.alive(other));
  // To keep a child, detach it first.
  const Entity kid = w.create();
  w.set_parent(kid, root);
  w.set_parent(kid, null_entity);
  w.destroy(root);
  EXPECT_TRUE(w.alive(kid));
}
