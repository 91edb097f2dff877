// Tests for systems/spawn.hpp: a person's joint entities, shared assets, hierarchy
// order, joint limits, and switching the joint level of detail at run time.
#include "systems/spawn.hpp"

#include <gtest/gtest.h>

#include "../components/test_bodies.hpp"
#include "components/joint.hpp"
#include "ecs/command_buffer.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

TEST(Spawn, PersonHasOneJointEntityPerTreeNodeInHierarchyOrder) {
  World w;
  const auto body = make_body_asset(test_bodies::stacked_body());
  const Entity p = systems::spawn_person(w, body, RootTransform{{1, 0, 2}, 0.5f});
  const Person& person = w.get<Person>(p);
  ASSERT_EQ(person.joints.size(), 4u);
  EXPECT_EQ(w.get<RootTransform>(p).translation, glm::vec3(1, 0, 2));
  for (std::size_t i = 0; i < person.joints.size(); ++i) {
    const Joint& j = w.get<Joint>(person.joints[i]);
    EXPECT_EQ(j.name, body->model.joints[i].name);
    EXPECT_EQ(j.person, p);
    EXPECT_EQ(j.angles, glm::vec3(0));
    EXPECT_EQ(w.get<BoundingCylinder>(person.joints[i]), body->cylinders[i]);
  }
  EXPECT_EQ(w.parent(person.joints[0]), p) << "the root joint hangs from the person";
  EXPECT_EQ(w.parent(person.joints[2]), person.joints[1]);
  EXPECT_EQ(w.parent(person.joints[3]), person.joints[0]);
  const auto& order = w.hierarchy_order();
  ASSERT_EQ(order.size(), 5u);
  EXPECT_EQ(order[0], p);
  EXPECT_EQ(order[1], person.joints[0]);
  EXPECT_EQ(systems::find_joint(w, p, "Chest"), person.joints[2]);
  EXPECT_EQ(systems::find_joint(w, p, "Tail"), null_entity);
}

TEST(Spawn, ManyHumansShareOneAsset) {
  World w;
  const auto body = make_body_asset(test_bodies::stacked_body());
  for (int i = 0; i < 1000; ++i) systems::spawn_person(w, body, RootTransform{{float(i), 0, 0}, 0});
  EXPECT_EQ(body.use_count(), 1001) << "one copy, referenced by every person";
  EXPECT_EQ(w.count<Joint>(), 4000u);
  EXPECT_EQ(w.hierarchy_order().size(), 5000u);
}

TEST(Spawn, AnglesClampToLimits) {
  World w;
  const Entity p = systems::spawn_person(w, make_body_asset(test_bodies::stacked_body()));
  Joint& chest = w.get<Joint>(systems::find_joint(w, p, "Chest"));
  EXPECT_TRUE(chest.set_angles({0.5f, -0.5f, 0.25f}));
  EXPECT_FALSE(chest.set_angles({3.0f, -3.0f, 0.0f}));
  EXPECT_EQ(chest.angles, glm::vec3(1.0f, -1.0f, 0.0f));
}

TEST(Spawn, JointLodSwitchesAtRunTimeAndFreezesAngles) {
  World w;
  const Entity p = systems::spawn_person(w, make_body_asset(test_bodies::stacked_body()));
  Joint& chest = w.get<Joint>(systems::find_joint(w, p, "Chest"));
  Joint& thigh = w.get<Joint>(systems::find_joint(w, p, "Left_Thigh"));
  chest.set_angles({0.2f, 0, 0});
  systems::set_joint_lod(w, p, 2);
  EXPECT_EQ(w.get<Person>(p).joint_lod, 2);
  EXPECT_TRUE(chest.fixed);
  EXPECT_FALSE(thigh.fixed);
  EXPECT_FALSE(chest.set_angles({0.5f, 0, 0}));
  EXPECT_EQ(chest.angles.x, 0.2f) << "a fixed joint keeps its angles";
  EXPECT_TRUE(thigh.set_angles({0.5f, 0, 0}));
  systems::set_joint_lod(w, p, 0);
  EXPECT_FALSE(chest.fixed);
  EXPECT_THROW(systems::set_joint_lod(w, p, 3), Error);
  EXPECT_THROW(systems::set_joint_lod(w, w.create(), 0), Error);
}

TEST(Spawn, DeferredSpawnThroughCommandBuffer) {
  World w;
  const auto body = make_body_asset(test_bodies::stacked_body());
  CommandBuffer cmd;
  cmd.run([body](World& world) { systems::spawn_person(world, body); });
  EXPECT_EQ(w.size(), 0u);
  cmd.apply(w);
  EXPECT_EQ(w.count<Person>(), 1u);
  EXPECT_EQ(w.count<Joint>(), 4u);
}
