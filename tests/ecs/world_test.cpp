// Tests for ecs/world.hpp: entity lifetime, stale handles, components, resources.
#include "ecs/world.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "components/motion.hpp"
#include "ecs/resources.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

TEST(World, CreateGivesDistinctLiveEntities) {
  World w;
  const Entity a = w.create(), b = w.create();
  EXPECT_NE(a, b);
  EXPECT_TRUE(w.alive(a));
  EXPECT_TRUE(w.alive(b));
  EXPECT_EQ(w.size(), 2u);
}

TEST(World, DestroyedHandleIsStaleEvenAfterSlotReuse) {
  World w;
  const Entity a = w.create(Position{1, 2, 3});
  w.destroy(a);
  EXPECT_FALSE(w.alive(a));
  const Entity b = w.create(Position{4, 5, 6});
  EXPECT_EQ(b.index, a.index) << "the slot is reused";
  EXPECT_NE(b.generation, a.generation);
  EXPECT_FALSE(w.alive(a));
  EXPECT_TRUE(w.alive(b));
  // Access through the stale handle is an error, never the new entity's data.
  EXPECT_THROW(w.get<Position>(a), Error);
  EXPECT_EQ(w.try_get<Position>(a), nullptr);
  EXPECT_FALSE(w.has<Position>(a));
  EXPECT_THROW(w.add<Velocity>(a), Error);
  EXPECT_THROW(w.remove<Position>(a), Error);
  EXPECT_THROW(w.destroy(a), Error);
  EXPECT_EQ(w.get<Position>(b).x, 4);
}

TEST(World, StaleHandleErrorSaysWhy) {
  World w;
  const Entity a = w.create(Position{});
  w.destroy(a);
  try {
    w.get<Position>(a);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("stale"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Position"), std::string::npos) << e.what();
  }
  EXPECT_THROW(w.get<Position>(null_entity), Error);
  EXPECT_THROW(w.get<Position>(Entity{12345, 0}), Error);
}

TEST(World, AddGetHasRemove) {
  World w;
  const Entity e = w.create();
  EXPECT_FALSE(w.has<Position>(e));
  w.add<Position>(e, 1.f, 2.f, 3.f);
  ASSERT_TRUE(w.has<Position>(e));
  EXPECT_EQ(w.get<Position>(e), (Position{1, 2, 3}));
  EXPECT_THROW(w.add<Position>(e), Error) << "adding twice is an error";
  w.set(e, Position{7, 8, 9});
  EXPECT_EQ(w.get<Position>(e).z, 9);
  EXPECT_TRUE(w.remove<Position>(e));
  EXPECT_FALSE(w.remove<Position>(e));
  EXPECT_FALSE(w.has<Position>(e));
  EXPECT_THROW(w.get<Position>(e), Error);
}

TEST(World, DestroyRemovesEveryComponent) {
  World w;
  const Entity e = w.create(Position{1, 1, 1}, Velocity{2, 2, 2});
  const Entity keep = w.create(Position{3, 3, 3}, Velocity{4, 4, 4});
  w.destroy(e);
  EXPECT_EQ(w.storage<Position>().size(), 1u);
  EXPECT_EQ(w.storage<Velocity>().size(), 1u);
  EXPECT_EQ(w.get<Position>(keep).x, 3);
  EXPECT_EQ(w.get<Velocity>(keep).x, 4);
}

struct Tracked {
  std::shared_ptr<int> counter;
  explicit Tracked(std::shared_ptr<int> c) : counter(std::move(c)) { ++*counter; }
  Tracked(Tracked&& o) noexcept = default;
  // Assigning over a live object ends it, so it gives up its count first.
  Tracked& operator=(Tracked&& o) noexcept {
    if (this != &o) {
      if (counter) --*counter;
      counter = std::move(o.counter);
    }
    return *this;
  }
  ~Tracked() {
    if (counter) --*counter;
  }
};

TEST(World, MoveOnlyComponentsAreDestroyedExactlyOnce) {
  auto live = std::make_shared<int>(0);
  {
    World w;
    Entity es[10];
    for (auto& e : es) {
      e = w.create();
      w.add<Tracked>(e, live);
    }
    EXPECT_EQ(*live, 10);
    w.remove<Tracked>(es[3]);
    w.destroy(es[0]);
    EXPECT_EQ(*live, 8);
  }
  EXPECT_EQ(*live, 0);
}

TEST(World, ClearDestroysAllAndInvalidatesHandles) {
  World w;
  const Entity a = w.create(Position{});
  w.emplace_resource<Config>();
  w.clear();
  EXPECT_EQ(w.size(), 0u);
  EXPECT_FALSE(w.alive(a));
  EXPECT_TRUE(w.has_resource<Config>()) << "resources survive clear()";
  const Entity b = w.create();
  EXPECT_TRUE(w.alive(b));
  EXPECT_FALSE(w.has<Position>(b));
}

TEST(World, ResourcesAreTypedSingletons) {
  World w;
  EXPECT_FALSE(w.has_resource<Time>());
  EXPECT_THROW(w.resource<Time>(), Error);
  w.emplace_resource<Time>().fixed_dt = 0.01;
  EXPECT_DOUBLE_EQ(w.resource<Time>().fixed_dt, 0.01);
  w.emplace_resource<Rng>(42u);
  w.emplace_resource<Config>().set("crowd", "1000");
  EXPECT_DOUBLE_EQ(w.resource<Config>().number("crowd", 0), 1000);
  EXPECT_DOUBLE_EQ(w.resource<Config>().number("missing", 5), 5);
  w.resource<Config>().set("bad", "12abc");
  EXPECT_THROW(w.resource<Config>().number("bad", 0), Error);
  w.remove_resource<Time>();
  EXPECT_EQ(w.try_resource<Time>(), nullptr);
}

TEST(World, StructuralChangeDuringIterationIsRefused) {
  World w;
  w.create(Position{});
  w.create(Position{});
  EXPECT_THROW(w.each<Position>([&](Entity, Position&) { w.create(); }), Error);
  EXPECT_THROW(w.each<Position>([&](Entity e, Position&) { w.add<Velocity>(e); }), Error);
  // After the failed iteration the world is usable again.
  EXPECT_NO_THROW(w.create());
  EXPECT_EQ(w.size(), 3u);
}
