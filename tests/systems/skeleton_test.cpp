// Tests for systems/skeleton.hpp: joint matrices against hand-computed cases,
// limit clamping, sub-chain recompute, root translation and heading, the ECS paths.
#include "systems/skeleton.hpp"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "../components/test_bodies.hpp"
#include "components/body_asset.hpp"
#include "ecs/scheduler.hpp"
#include "systems/spawn.hpp"
#include "tube_body.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

void expect_mat_near(const glm::mat4& a, const glm::mat4& b, float tol = 2e-6f) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(a[c][r], b[c][r], tol) << "column " << c << " row " << r;
}
glm::vec3 apply(const glm::mat4& m, glm::vec3 p) { return glm::vec3(m * glm::vec4(p, 1.0f)); }
void expect_vec_near(glm::vec3 a, glm::vec3 b, float tol = 2e-6f) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// A single joint or a chain along +y with centres at y = 1, 2, 3, no limits in the way.
struct Chain {
  std::vector<std::int16_t> parents;
  std::vector<glm::vec3> centres;
  std::vector<glm::vec3> angles;
  std::vector<glm::mat4> world;
  explicit Chain(int n) {
    for (int i = 0; i < n; ++i) {
      parents.push_back(static_cast<std::int16_t>(i - 1));
      centres.push_back({0, float(i + 1), 0});
      angles.push_back(glm::vec3(0));
      world.push_back(glm::mat4(1));
    }
  }
  void run(glm::mat4 root = glm::mat4(1), std::size_t from = 0, std::size_t to = SIZE_MAX) {
    systems::SkeletonJob job;
    job.parents = parents;
    job.centres = centres;
    job.angles = angles;
    job.root = root;
    job.world = world;
    job.from = from;
    job.to = to;
    job.run();
  }
};

}  // namespace

TEST(FastSinCos, MatchesStdOverAWideRange) {
  float worst = 0;
  for (int i = -200000; i <= 200000; ++i) {
    const float x = static_cast<float>(i) * 1e-3f;  // -200 .. 200 rad
    float s, c;
    systems::fast_sincos(x, s, c);
    worst = std::max({worst, std::abs(s - static_cast<float>(std::sin(double(x)))),
                      std::abs(c - static_cast<float>(std::cos(double(x))))});
  }
  EXPECT_LT(worst, 3e-7f);
  float s, c;
  systems::fast_sincos(0.0f, s, c);
  EXPECT_EQ(s, 0.0f);
  EXPECT_EQ(c, 1.0f);
  std::vector<float> xs{0.1f, -2.0f, 3.1f, 1e4f}, ss(4), cs(4);
  systems::fast_sincos(xs.data(), ss.data(), cs.data(), xs.size());
  for (std::size_t i = 0; i < xs.size(); ++i) {
    EXPECT_NEAR(ss[i], std::sin(xs[i]), 3e-7f);
    EXPECT_NEAR(cs[i], std::cos(xs[i]), 3e-7f);
  }
}

TEST(Skeleton, SingleJointAboutX) {
  Chain ch(1);
  ch.angles[0] = {kPi / 2, 0, 0};
  ch.run();
  // +90° about +x (right-hand rule) about the centre (0,1,0): a point one metre
  // below the centre, (0,0,0), swings back to (0,1,-1); a point in front, (0,1,1), goes down.
  expect_vec_near(apply(ch.world[0], {0, 0, 0}), {0, 1, -1});
  expect_vec_near(apply(ch.world[0], {0, 1, 1}), {0, 0, 0});
  expect_vec_near(apply(ch.world[0], {0, 1, 0}), {0, 1, 0});
  expect_mat_near(ch.world[0], systems::joint_local_matrix({0, 1, 0}, ch.angles[0]));
}

TEST(Skeleton, SingleJointAboutY) {
  Chain ch(1);
  ch.angles[0] = {0, kPi / 2, 0};
  ch.run();
  // +90° about +y takes +x to -z and +z to +x; the centre's height is kept.
  expect_vec_near(apply(ch.world[0], {1, 1, 0}), {0, 1, -1});
  expect_vec_near(apply(ch.world[0], {0, 5, 1}), {1, 5, 0});
}

TEST(Skeleton, SingleJointAboutZ) {
  Chain ch(1);
  ch.angles[0] = {0, 0, kPi / 2};
  ch.run();
  // +90° about +z takes +x to +y: a point below the centre swings to +x (abduction of a left limb).
  expect_vec_near(apply(ch.world[0], {0, 0, 0}), {1, 1, 0});
  expect_vec_near(apply(ch.world[0], {1, 1, 0}), {0, 2, 0});
}

TEST(Skeleton, CombinedAnglesApplyRxThenRyThenRzOnTheRight) {
  Chain ch(1);
  ch.angles[0] = {0.3f, -0.7f, 1.1f};
  ch.run();
  expect_mat_near(ch.world[0], systems::joint_local_matrix({0, 1, 0}, ch.angles[0]));
  // Explicitly: Rx·Ry·Rz applied to a point relative to the centre.
  const glm::mat4 rx = glm::rotate(glm::mat4(1), 0.3f, glm::vec3(1, 0, 0));
  const glm::mat4 ry = glm::rotate(glm::mat4(1), -0.7f, glm::vec3(0, 1, 0));
  const glm::mat4 rz = glm::rotate(glm::mat4(1), 1.1f, glm::vec3(0, 0, 1));
  const glm::vec3 p{0.2f, 0.4f, -0.3f};
  expect_vec_near(apply(ch.world[0], p), glm::vec3(0, 1, 0) + apply(rx * ry * rz, p - glm::vec3(0, 1, 0)));
}

TEST(Skeleton, ThreeJointChainHandComputed) {
  Chain ch(3);                      // centres (0,1,0), (0,2,0), (0,3,0)
  ch.angles[0] = {0, 0, kPi / 2};   // the whole chain tips over to +x about (0,1,0)
  ch.angles[1] = {0, 0, -kPi / 2};  // the second link turns back upright about its (moved) centre
  ch.angles[2] = {kPi / 2, 0, 0};   // the third swings its far end backwards
  ch.run();
  // Joint 1's centre (0,2,0) is carried by joint 0 to (-1,1,0).
  expect_vec_near(apply(ch.world[0], {0, 2, 0}), {-1, 1, 0});
  expect_vec_near(apply(ch.world[1], {0, 2, 0}), {-1, 1, 0});
  // Joint 2's centre (0,3,0): joint 1 makes the link upright again, so it lands at (-1,2,0).
  expect_vec_near(apply(ch.world[1], {0, 3, 0}), {-1, 2, 0});
  expect_vec_near(apply(ch.world[2], {0, 3, 0}), {-1, 2, 0});
  // A point 1 m above joint 2, (0,4,0): Rx(+90°) on (0,1,0) gives (0,0,1); then upright chain offset.
  expect_vec_near(apply(ch.world[2], {0, 4, 0}), {-1, 2, 1});
  // Products down the tree equal the reference composition.
  const glm::mat4 m0 = systems::joint_local_matrix(ch.centres[0], ch.angles[0]);
  const glm::mat4 m1 = m0 * systems::joint_local_matrix(ch.centres[1], ch.angles[1]);
  const glm::mat4 m2 = m1 * systems::joint_local_matrix(ch.centres[2], ch.angles[2]);
  expect_mat_near(ch.world[0], m0);
  expect_mat_near(ch.world[1], m1);
  expect_mat_near(ch.world[2], m2);
  for (const glm::mat4& m : ch.world) EXPECT_EQ(glm::vec4(m[0][3], m[1][3], m[2][3], m[3][3]), glm::vec4(0, 0, 0, 1));
}

TEST(Skeleton, RestPoseIsExactlyIdentityAndRoot) {
  Chain ch(3);
  ch.run();
  for (const glm::mat4& m : ch.world) EXPECT_EQ(m, glm::mat4(1));
  const glm::mat4 root = systems::root_matrix(RootTransform{{2, 0, -1}, 0});
  ch.run(root);
  for (const glm::mat4& m : ch.world) EXPECT_EQ(m, root);
}

TEST(Skeleton, RootTranslationAndHeading) {
  const RootTransform r{{3, 0.5f, -2}, kPi / 2};
  const glm::mat4 root = systems::root_matrix(r);
  // Heading +90° about +y: the body's forward +z turns to +x.
  expect_vec_near(glm::vec3(root * glm::vec4(0, 0, 1, 0)), {1, 0, 0});
  expect_vec_near(apply(root, {0, 0, 0}), {3, 0.5f, -2});
  expect_mat_near(root, glm::rotate(glm::translate(glm::mat4(1), r.translation), r.heading, glm::vec3(0, 1, 0)));
  Chain ch(2);
  ch.angles[1] = {0.4f, 0, 0};
  ch.run(root);
  expect_mat_near(ch.world[1], root * systems::joint_local_matrix(ch.centres[1], ch.angles[1]));
}

TEST(Skeleton, LimitsClampTheAngles) {
  Chain ch(2);
  std::vector<glm::vec3> lo(2, glm::vec3(-0.5f)), hi(2, glm::vec3(0.25f));
  ch.angles[0] = {2.0f, -3.0f, 0.1f};
  systems::SkeletonJob job;
  job.parents = ch.parents;
  job.centres = ch.centres;
  job.angles = ch.angles;
  job.min = lo;
  job.max = hi;
  job.world = ch.world;
  job.run();
  expect_mat_near(ch.world[0], systems::joint_local_matrix(ch.centres[0], {0.25f, -0.5f, 0.1f}));
}

TEST(Skeleton, JobRejectsBadInput) {
  Chain ch(3);
  systems::SkeletonJob job;
  job.parents = ch.parents;
  job.centres = ch.centres;
  job.angles = ch.angles;
  job.world = std::span<glm::mat4>(ch.world).first(2);
  EXPECT_THROW(job.run(), std::invalid_argument);
  job.world = ch.world;
  ch.parents[1] = 2;
  EXPECT_THROW(job.run(), std::invalid_argument);
}

TEST(Skeleton, LayoutSubtreeEnds) {
  const BodyModel b = test_bodies::stacked_body();  // Hip, Abdomen, Chest, Left_Thigh (child of Hip)
  const auto l = systems::make_skeleton_layout(b);
  EXPECT_EQ(l->subtree_end, (std::vector<std::uint16_t>{4, 3, 3, 4}));
  EXPECT_EQ(l->parents, (std::vector<std::int16_t>{-1, 0, 1, 0}));
}

TEST(Skeleton, SubChainRecomputeEqualsFullRecompute) {
  // A branching tree of 30 joints; change the angles of one subtree, recompute only it.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  BodyModel b;
  for (int i = 0; i < 30; ++i) {
    JointDef d;
    d.name = std::to_string(i);
    d.name.insert(d.name.begin(), 'j');
    d.parent = i == 0 ? -1 : (i % 3 == 0 ? i / 2 : i - 1);
    d.centre = {u(rng), u(rng), u(rng)};
    d.min = glm::vec3(-10);
    d.max = glm::vec3(10);
    b.joints.push_back(d);
  }
  const auto layout = systems::make_skeleton_layout(b);
  SkeletonPose s{std::vector<glm::vec3>(30), std::vector<glm::mat4>(30)};
  for (auto& a : s.angles) a = {u(rng), u(rng), u(rng)};
  const glm::mat4 root = systems::root_matrix(RootTransform{{1, 0, 2}, 0.3f});
  systems::compute_pose(*layout, s, root);
  const std::size_t j = 7, end = layout->subtree_end[j];
  ASSERT_GT(end, j + 1);
  auto in_subtree = [&](std::size_t i) {
    int a = static_cast<int>(i);
    while (a > static_cast<int>(j)) a = layout->parents[a];
    return a == static_cast<int>(j);
  };
  for (std::size_t i = 0; i < 30; ++i) {
    if (in_subtree(i)) {
      ASSERT_LT(i, end);
      s.angles[i] += glm::vec3(0.2f, -0.1f, 0.3f);
    }
  }
  SkeletonPose full = s;
  systems::compute_pose(*layout, full, root);
  const std::vector<glm::mat4> before = s.world;
  systems::compute_pose(*layout, s, root, j, end);
  for (std::size_t i = 0; i < 30; ++i) {
    EXPECT_EQ(s.world[i], full.world[i]) << "joint " << i;
    if (i < j || i >= end) {
      EXPECT_EQ(s.world[i], before[i]) << "joint " << i << " is outside the sub-chain";
    }
  }
}

TEST(Skeleton, EcsUpdateWritesJointTransformsAndClamps) {
  World w;
  const auto body = make_body_asset(test_bodies::stacked_body());  // limits ±1 rad
  const RootTransform root{{1, 0, 2}, 0.5f};
  const Entity p = systems::spawn_person(w, body, root);
  const Entity q = systems::spawn_person(w, body);
  systems::attach_skeletons(w);
  EXPECT_EQ(w.get<Skeleton>(p).layout, w.get<Skeleton>(q).layout) << "one layout per body";
  const Person& person = w.get<Person>(p);
  for (Entity j : person.joints) EXPECT_EQ(w.get<JointTransform>(j).world, systems::root_matrix(root));
  w.get<Joint>(person.joints[1]).angles = {0.2f, 5.0f, 0};  // y beyond the limit of 1
  w.get<Joint>(person.joints[2]).angles = {0, 0, -0.4f};
  systems::update_skeletons(w);
  const glm::mat4 m1 = systems::root_matrix(root) *
                       systems::joint_local_matrix(body->model.joints[1].centre, {0.2f, 1.0f, 0});
  const glm::mat4 m2 = m1 * systems::joint_local_matrix(body->model.joints[2].centre, {0, 0, -0.4f});
  expect_mat_near(w.get<JointTransform>(person.joints[1]).world, m1);
  expect_mat_near(w.get<JointTransform>(person.joints[2]).world, m2);
  EXPECT_EQ(w.get<Joint>(person.joints[1]).angles, glm::vec3(0.2f, 5.0f, 0)) << "the Joint itself is not changed";
  EXPECT_EQ(w.get<Skeleton>(p).updates, 2u);
  EXPECT_EQ(w.get<JointTransform>(w.get<Person>(q).joints[2]).world, glm::mat4(1));
}

TEST(Skeleton, EcsSubChainUpdate) {
  World w;
  const auto body = make_body_asset(test_bodies::stacked_body());
  const Entity p = systems::spawn_person(w, body, RootTransform{{0, 0, 0}, 1.0f});
  systems::attach_skeleton(w, p);
  const Person& person = w.get<Person>(p);
  w.get<Joint>(person.joints[1]).angles = {0.5f, 0, 0};  // Abdomen: subtree [1, 3)
  w.get<Joint>(person.joints[3]).angles = {0.7f, 0, 0};  // Left_Thigh: not in it
  const auto& layout = *w.get<Skeleton>(p).layout;
  systems::update_skeleton(w, p, 1, layout.subtree_end[1]);
  EXPECT_NE(w.get<JointTransform>(person.joints[2]).world, systems::root_matrix(RootTransform{{0, 0, 0}, 1.0f}));
  EXPECT_EQ(w.get<JointTransform>(person.joints[3]).world, systems::root_matrix(RootTransform{{0, 0, 0}, 1.0f}))
      << "the thigh is outside the sub-chain";
  World w2;
  EXPECT_THROW(systems::update_skeleton(w2, w2.create()), Error);
  EXPECT_THROW(systems::attach_skeleton(w2, w2.create()), Error);
}

TEST(Skeleton, SchedulerRunsTheSystemInParallel) {
  World w;
  const auto body = make_body_asset(test_bodies::stacked_body());
  std::vector<Entity> ps;
  for (int i = 0; i < 100; ++i)
    ps.push_back(systems::spawn_person(w, body, RootTransform{{float(i), 0, 0}, 0.01f * i}));
  systems::attach_skeletons(w);
  for (Entity p : ps) w.get<Joint>(w.get<Person>(p).joints[2]).angles = {0.3f, 0.2f, 0.1f};
  Scheduler::Options o;
  o.threads = 2;
  Scheduler s(o);
  s.add("skeleton", Stage::Update, systems::update_skeletons_system);
  s.run_stage(w, Stage::Update);
  for (Entity p : ps) {
    const RootTransform& r = w.get<RootTransform>(p);
    const glm::mat4 want = systems::root_matrix(r) *
                           systems::joint_local_matrix(body->model.joints[2].centre, {0.3f, 0.2f, 0.1f});
    expect_mat_near(w.get<JointTransform>(w.get<Person>(p).joints[2]).world, want, 1e-5f);
  }
}

TEST(Skeleton, LongChainBeyondTheStackBuffers) {
  Chain ch(300);
  for (auto& a : ch.angles) a = {0.001f, -0.002f, 0.01f};
  ch.run();
  glm::mat4 want(1);
  for (int i = 0; i < 300; ++i) {
    want = want * systems::joint_local_matrix(ch.centres[i], ch.angles[i]);
    if (i % 50 == 49) {
      expect_mat_near(ch.world[i], want, 3e-3f);  // float rounding over hundreds of metres of chain
    }
  }
}

TEST(Skeleton, LevelOrderVisitsParentsFirst) {
  const auto l = systems::make_skeleton_layout(test_bodies::tube_man());
  ASSERT_EQ(l->level_order.size(), l->size());
  std::vector<bool> done(l->size(), false);
  for (std::uint16_t i : l->level_order) {
    if (l->parents[i] >= 0) {
      EXPECT_TRUE(done[l->parents[i]]) << "joint " << i;
    }
    done[i] = true;
  }
}
