// Tests for systems/physics.hpp: the dissertation's physics tests made exact —
// elastic and inelastic bounces, contacts with rims, corners and several primitives
// in one step, no tunnelling at 100 m/s, moving limbs pushing balls, long runs.
#include "systems/physics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
constexpr double kDt = 1.0 / 60;

RigidBall bouncy(double e) {
  RigidBall b;
  b.restitution = e;
  b.sliding_friction = 0;
  b.rolling_friction = 0;
  return b;
}

// A limb: a bare entity with a cylinder and a joint matrix (no person needed).
Entity add_limb(World& w, BoundingCylinder c, const glm::mat4& m) { return w.create(c, JointTransform{m}); }

double energy(const BallState& s, double mass) {
  return mass * (0.5 * glm::dot(s.velocity, s.velocity) + 9.81 * s.position.y);
}
}  // namespace

TEST(CylinderDistance, SideDiskAndRim) {
  const BoundingCylinder c{1, {0, 1, 0}, 0.4f, 0.1f};  // y-aligned, from y = 0.8 to 1.2
  glm::dvec3 n;
  EXPECT_NEAR(systems::cylinder_distance(c, {0.3, 1.0, 0}, &n), 0.2, 1e-7);
  EXPECT_EQ(n, glm::dvec3(1, 0, 0));
  EXPECT_NEAR(systems::cylinder_distance(c, {0, 1.5, 0}, &n), 0.3, 1e-7);
  EXPECT_EQ(n, glm::dvec3(0, 1, 0));
  EXPECT_NEAR(systems::cylinder_distance(c, {0.4, 1.6, 0}, &n), 0.5, 1e-6);  // 3-4-5 from the rim
  EXPECT_NEAR(n.x, 0.6, 1e-6);
  EXPECT_NEAR(n.y, 0.8, 1e-6);
  EXPECT_LT(systems::cylinder_distance(c, {0, 1.0, 0}, &n), 0) << "inside";
}

TEST(Physics, ElasticBounceKeepsItsApexFor100000Steps) {
  World w;
  systems::add_room(w, 5, 5, 1.0, 0.0);
  w.emplace_resource<PhysicsSettings>();
  const RigidBall ball = bouncy(1.0);
  const Entity e = systems::spawn_ball(w, ball, {0, 1.0 + ball.radius, 0}, {}, true);
  ThreadPool pool(1);
  for (int i = 0; i < 100000; ++i) systems::step_physics(w, kDt, &pool);
  const auto& apex = w.get<ApexLog>(e).heights;
  ASSERT_GT(apex.size(), 1000u);
  for (double h : apex) ASSERT_NEAR(h, 1.0, 1e-3) << "within 0.1% of the drop height";
  EXPECT_FALSE(std::isnan(w.get<BallState>(e).position.y));
}

TEST(Physics, InelasticApexesFallByRestitutionSquaredThenRest) {
  World w;
  systems::add_room(w, 5, 5, 1.0, 1.0);
  const double e = 0.8;
  const RigidBall ball = bouncy(e);
  const Entity b = systems::spawn_ball(w, ball, {0, 2.0 + ball.radius, 0}, {}, true);
  for (int i = 0; i < 60 * 20; ++i) systems::step_physics(w, kDt);
  const auto& apex = w.get<ApexLog>(b).heights;
  ASSERT_GE(apex.size(), 10u);
  for (std::size_t k = 1; k < 10; ++k) EXPECT_NEAR(apex[k] / apex[k - 1], e * e, 0.01 * e * e) << "bounce " << k;
  // At rest on the floor: not sinking, not jittering.
  for (int i = 0; i < 120; ++i) {
    systems::step_physics(w, kDt);
    const BallState& s = w.get<BallState>(b);
    ASSERT_TRUE(s.resting);
    ASSERT_NEAR(s.position.y, ball.radius, 1e-9);
    ASSERT_EQ(s.velocity, glm::dvec3(0.0));
  }
}

TEST(Physics, RollingBallComesToRest) {
  World w;
  systems::add_room(w, 50, 50);
  RigidBall ball;
  const Entity b = systems::spawn_ball(w, ball, {0, ball.radius, 0}, {2, 0, 0});
  for (int i = 0; i < 60 * 30; ++i) systems::step_physics(w, kDt);
  const BallState& s = w.get<BallState>(b);
  EXPECT_EQ(s.velocity, glm::dvec3(0.0));
  // Rolling resistance c g decelerates: distance v^2 / (2 c g).
  EXPECT_NEAR(s.position.x, 4.0 / (2 * ball.rolling_friction * 9.81), 0.05);
  EXPECT_NEAR(s.position.y, ball.radius, 1e-9);
}

TEST(Physics, FastBallsNeverTunnel) {
  World w;
  systems::add_room(w, 3, 3);
  // A 5 cm thick horizontal bar across the room at z = 1.
  add_limb(w, BoundingCylinder{0, {0, 1, 1}, 6.0f, 0.025f}, glm::mat4(1.0f));
  const RigidBall ball = bouncy(0.9);
  const Entity at_wall = systems::spawn_ball(w, ball, {0, 1.5, 0}, {100, 0, 7});
  const Entity at_floor = systems::spawn_ball(w, ball, {1, 1.5, -1}, {3, -100, 0});
  const Entity at_limb = systems::spawn_ball(w, ball, {-1, 1.0, -2}, {0, 0, 100});
  for (int i = 0; i < 600; ++i) {
    systems::step_physics(w, kDt);
    for (Entity e : {at_wall, at_floor, at_limb}) {
      const glm::dvec3 p = w.get<BallState>(e).position;
      ASSERT_LE(std::abs(p.x), 3 - ball.radius + 1e-3) << "step " << i;
      ASSERT_LE(std::abs(p.z), 3 - ball.radius + 1e-3) << "step " << i;
      ASSERT_GE(p.y, ball.radius - 1e-3) << "step " << i;
    }
    if (i == 1) {  // the 100 m/s ball reaches the bar during the second step
      EXPECT_LT(w.get<BallState>(at_limb).position.z, 1.0) << "bounced off the bar, not through it";
      EXPECT_LT(w.get<BallState>(at_limb).velocity.z, 0.0) << "reflected by the bar";
    }
  }
}

TEST(Physics, RimCornerAndTwoPrimitivesInOneStep) {
  World w;
  systems::add_room(w, 2, 2, 1.0, 0.0);
  // A y-aligned post near the wall-floor corner: the ball hits the post's rim, the
  // wall and the floor in quick succession, several within single steps.
  add_limb(w, BoundingCylinder{1, {1.5f, 0.3f, 1.5f}, 0.6f, 0.1f}, glm::mat4(1.0f));
  w.emplace_resource<PhysicsSettings>().limb_restitution = 1.0;
  const RigidBall ball = bouncy(1.0);
  const Entity b = systems::spawn_ball(w, ball, {1.1, 0.8, 1.1}, {4, -3, 4});
  const double e0 = energy(w.get<BallState>(b), ball.mass);
  std::uint64_t limb_hits = 0;
  for (int i = 0; i < 600; ++i) {
    systems::step_physics(w, kDt);
    limb_hits += w.resource<systems::PhysicsStats>().limb_contacts;
    const BallState& s = w.get<BallState>(b);
    ASSERT_LE(energy(s, ball.mass), e0 * (1 + 1e-6)) << "no energy gained, step " << i;
    ASSERT_GE(s.position.y, ball.radius - 1e-3);
    ASSERT_LE(s.position.x, 2 - ball.radius + 1e-3);
    ASSERT_LE(s.position.z, 2 - ball.radius + 1e-3);
    glm::dvec3 n;
    const double d = systems::cylinder_distance(BoundingCylinder{1, {1.5f, 0.3f, 1.5f}, 0.6f, 0.1f}, s.position, &n);
    ASSERT_GE(d, ball.radius - 1e-3) << "no penetration of the post, step " << i;
  }
  EXPECT_GT(limb_hits, 0u);
}

TEST(Physics, MovingLimbPushesRestingBallByOnePlusE) {
  World w;
  systems::add_room(w, 10, 10);
  w.emplace_resource<PhysicsSettings>().limb_restitution = 1.0;
  RigidBall ball;
  ball.restitution = 0.5;
  ball.sliding_friction = 0;
  const Entity b = systems::spawn_ball(w, ball, {0, ball.radius, 0});
  // A horizontal bar along x at ball height, sweeping +z at 2 m/s.
  const Entity limb = add_limb(w, BoundingCylinder{0, {0, float(ball.radius), -0.2f}, 1.0f, 0.05f}, glm::mat4(1.0f));
  const double speed = 2.0;
  double z = 0;
  for (int i = 0; i < 6; ++i) {
    w.get<JointTransform>(limb).world = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, float(z)));
    systems::step_physics(w, kDt);
    z += speed * kDt;
  }
  const BallState& s = w.get<BallState>(b);
  EXPECT_NEAR(s.velocity.z, (1 + ball.restitution) * speed, 0.01 * speed);
  EXPECT_NEAR(s.velocity.x, 0, 1e-9);
}

TEST(Physics, GraspedBallFollowsItsJoint) {
  World w;
  systems::add_room(w, 5, 5);
  const Entity hand = w.create(JointTransform{glm::translate(glm::mat4(1.0f), glm::vec3(1, 1, 0))});
  const Entity b = systems::spawn_ball(w, RigidBall{}, {0, 3, 0});
  w.add<Grasped>(b, hand, glm::dvec3(0, 0.8, 0.1));
  systems::step_physics(w, kDt);
  EXPECT_NEAR(w.get<BallState>(b).position.x, 1.0, 1e-6);
  EXPECT_NEAR(w.get<BallState>(b).position.y, 1.8, 1e-6);
  w.get<JointTransform>(hand).world = glm::translate(glm::mat4(1.0f), glm::vec3(1.5f, 1, 0));
  systems::step_physics(w, kDt);
  EXPECT_NEAR(w.get<BallState>(b).velocity.x, 0.5 / kDt, 1e-3) << "released with the hand's velocity";
}

TEST(Physics, AGraspedBallStopsAtAWallItsHandReachesThrough) {
  World w;
  systems::add_room(w, 2, 2);
  const Entity hand = w.create(JointTransform{glm::translate(glm::mat4(1.0f), glm::vec3(1.95f, 1, 0))});
  const Entity b = systems::spawn_ball(w, RigidBall{}, {0, 1, 0});
  w.add<Grasped>(b, hand, glm::dvec3(0.0));
  systems::step_physics(w, kDt);
  EXPECT_NEAR(w.get<BallState>(b).position.x, 2 - RigidBall{}.radius, 1e-9) << "on the wall's surface, not in it";
  EXPECT_NEAR(w.get<BallState>(b).position.y, 1.0, 1e-9);
}

TEST(Physics, BallsCollideWithEachOther) {
  World w;
  systems::add_room(w, 10, 10);
  RigidBall ball = bouncy(1.0);
  const Entity a = systems::spawn_ball(w, ball, {-1, ball.radius, 0}, {3, 0, 0});
  const Entity c = systems::spawn_ball(w, ball, {1, ball.radius, 0}, {-3, 0, 0});
  for (int i = 0; i < 30; ++i) systems::step_physics(w, kDt);
  EXPECT_LT(w.get<BallState>(a).velocity.x, -2.9) << "equal masses exchange velocities";
  EXPECT_GT(w.get<BallState>(c).velocity.x, 2.9);
  EXPECT_GE(glm::length(w.get<BallState>(c).position - w.get<BallState>(a).position), 2 * ball.radius - 1e-6);
}

TEST(Physics, MillionStepsOfRandomThrowsStayFinite) {
  World w;
  systems::add_room(w, 4, 4);
  w.emplace_resource<PhysicsSettings>().air_density = 1.2;
  add_limb(w, BoundingCylinder{1, {0, 1, 0}, 1.0f, 0.15f}, glm::mat4(1.0f));
  Rng rng(5);
  std::vector<Entity> balls;
  for (int i = 0; i < 100; ++i)
    balls.push_back(systems::spawn_ball(w, RigidBall{}, {rng.uniform(-3, 3), rng.uniform(0.2, 2.5), rng.uniform(-3, 3)},
                                        {rng.normal(0, 8), rng.normal(0, 8), rng.normal(0, 8)}));
  ThreadPool pool(2);
  for (int step = 0; step < 10000; ++step) {  // 100 balls x 10,000 steps
    systems::step_physics(w, kDt, &pool);
    if (step % 500 == 0)
      for (Entity e : balls) {
        BallState& s = w.get<BallState>(e);
        if (glm::length(s.velocity) < 0.5) s.velocity = {rng.normal(0, 8), rng.uniform(2, 9), rng.normal(0, 8)};
      }
  }
  for (Entity e : balls) {
    const BallState& s = w.get<BallState>(e);
    for (int k = 0; k < 3; ++k) {
      ASSERT_TRUE(std::isfinite(s.position[k]));
      ASSERT_TRUE(std::isfinite(s.velocity[k]));
    }
    ASSERT_LE(std::abs(s.position.x), 4.0);
    ASSERT_GE(s.position.y, 0.0);
  }
}

TEST(Physics, OneAndManyThreadsAgree) {
  auto run = [](unsigned threads) {
    World w;
    systems::add_room(w, 4, 4);
    Rng rng(9);
    for (int i = 0; i < 300; ++i)
      systems::spawn_ball(w, RigidBall{}, {rng.uniform(-3, 3), rng.uniform(0.2, 2.5), rng.uniform(-3, 3)},
                          {rng.normal(0, 4), rng.normal(0, 4), rng.normal(0, 4)});
    ThreadPool pool(threads);
    for (int i = 0; i < 300; ++i) systems::step_physics(w, kDt, &pool);
    return w.hash<BallState>();
  };
  EXPECT_EQ(run(1), run(3));
}

TEST(Physics, BadBallsAreRefused) {
  World w;
  RigidBall b;
  b.radius = -1;
  EXPECT_THROW(systems::spawn_ball(w, b, {0, 1, 0}), Error);
  EXPECT_THROW(systems::spawn_ball(w, RigidBall{}, {0, std::nan(""), 0}), Error);
}

TEST(Physics, IgnorePersonPassesThroughThatPersonsLimbsOnly) {
  // Two identical horizontal bars under two falling balls; both bars belong to
  // "persons" (Joint::person). The ball marked IgnorePerson for the first person
  // falls through its bar to the floor; the other ball bounces off its bar.
  World w;
  systems::add_room(w, 5, 5);
  const Entity alice = w.create(), bob = w.create();
  auto bar = [&](Entity person, float x) {
    const Entity j = add_limb(w, BoundingCylinder{0, {x, 1.0f, 0}, 0.6f, 0.05f}, glm::mat4(1.0f));
    Joint joint;
    joint.person = person;
    w.add<Joint>(j, joint);
  };
  bar(alice, -1);
  bar(bob, 1);
  const Entity through = systems::spawn_ball(w, RigidBall{}, {-1, 1.6, 0});
  const Entity blocked = systems::spawn_ball(w, RigidBall{}, {1, 1.6, 0});
  w.add<IgnorePerson>(through, alice);
  double min_through = 10, min_blocked = 10;
  for (int i = 0; i < 60; ++i) {
    systems::step_physics(w, kDt);
    min_through = std::min(min_through, w.get<BallState>(through).position.y);
    min_blocked = std::min(min_blocked, w.get<BallState>(blocked).position.y);
  }
  EXPECT_LT(min_through, 0.5) << "fell past alice's bar";
  EXPECT_GT(min_blocked, 1.0 + 0.05 + 0.11 - 1e-3) << "stopped by bob's bar";
}
