// Tests for systems/keyframe.hpp: easing, the angle <-> quaternion conversions
// (convention, round trips, continuity at ±π and at gimbal lock), joint and pose
// interpolation, make_pose, and the keyframe player on the shipped man with the
// shipped walk postures.
#include "systems/keyframe.hpp"

#include <gtest/gtest.h>

#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "components/body_asset.hpp"
#include "ecs/error.hpp"
#include "ecs/scheduler.hpp"
#include "ecs/world.hpp"
#include "io/joint_file.hpp"
#include "io/posture_file.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

using namespace simhuman;

namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kDt = 1.0f / 60;

std::string data(const std::string& file) { return std::string(SIMHUMAN_SOURCE_DIR) + "/data/" + file; }

// The man is loaded once: every test reads it, none changes it.
const std::shared_ptr<const BodyAsset>& man() {
  static const auto body = make_body_asset(io::load_body(data("man.dat")));
  return body;
}
std::shared_ptr<const PoseKey> man_pose(const std::string& name) {
  return systems::make_pose(man()->model, io::read_posture(data(name + ".pos"), &man()->model));
}

// Same rotation: q and −q are equal rotations, so compare |dot|.
void expect_same_rotation(const glm::quat& a, const glm::quat& b, float tol = 1e-6f) {
  EXPECT_GT(std::abs(glm::dot(glm::normalize(a), glm::normalize(b))), 1 - tol)
      << "(" << a.w << " " << a.x << " " << a.y << " " << a.z << ") vs (" << b.w << " " << b.x << " " << b.y << " "
      << b.z << ")";
}
void expect_vec_near(glm::vec3 a, glm::vec3 b, float tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// Rotation angle between two rotations, radians.
float angle_between(const glm::quat& a, const glm::quat& b) {
  const float d = std::min(1.0f, std::abs(glm::dot(glm::normalize(a), glm::normalize(b))));
  return 2 * std::acos(d);
}

// A world with one Time resource (dt = 1/60) that runs keyframe_system directly.
struct Stage {
  ecs::World w;
  Stage() { w.emplace_resource<ecs::Time>().dt = kDt; }
  void step(int n = 1) {
    for (int i = 0; i < n; ++i)
      systems::keyframe_system(ecs::Query<const Person, KeyframePlayer>(w, nullptr), ecs::Query<Joint>(w, nullptr),
                               ecs::Res<const ecs::Time>(w.resource<ecs::Time>()));
  }
  glm::vec3 angles(ecs::Entity person, std::size_t joint) {
    return w.get<Joint>(w.get<Person>(person).joints[joint]).angles;
  }
};

std::shared_ptr<const KeyframeClip> walk_clip(bool loop, Easing easing = Easing::linear) {
  auto clip = std::make_shared<KeyframeClip>();
  clip->name = "walk";
  clip->keys = {{man_pose("walk1"), 0.5f, easing}, {man_pose("walk2"), 0.5f, easing}};
  clip->loop = loop;
  return clip;
}

// A posture of only some joints of another.
Posture only(const Posture& p, std::initializer_list<const char*> names, std::string name) {
  Posture out;
  out.name = std::move(name);
  for (const char* n : names)
    for (const JointAngles& ja : p.joints)
      if (ja.joint == n) out.joints.push_back(ja);
  return out;
}

}  // namespace

// ---- easing -----------------------------------------------------------------

TEST(Ease, EndPointsMidpointsAndMonotonic) {
  for (Easing e : {Easing::linear, Easing::ease_in_out, Easing::ease_in, Easing::ease_out}) {
    EXPECT_EQ(systems::ease(e, 0), 0.0f);
    EXPECT_EQ(systems::ease(e, 1), 1.0f);
    EXPECT_EQ(systems::ease(e, -0.5f), 0.0f);
    EXPECT_EQ(systems::ease(e, 2), 1.0f);
    EXPECT_EQ(systems::ease(e, std::nanf("")), 0.0f);
    float prev = 0;
    for (int i = 1; i <= 1000; ++i) {
      const float v = systems::ease(e, float(i) / 1000);
      EXPECT_GE(v, prev) << "easing " << int(e) << " at " << i;
      prev = v;
    }
  }
  EXPECT_FLOAT_EQ(systems::ease(Easing::linear, 0.5f), 0.5f);
  EXPECT_FLOAT_EQ(systems::ease(Easing::ease_in_out, 0.5f), 0.5f);
  EXPECT_FLOAT_EQ(systems::ease(Easing::ease_in, 0.5f), 0.25f);
  EXPECT_FLOAT_EQ(systems::ease(Easing::ease_out, 0.5f), 0.75f);
  // ease_in_out starts and ends at rest: its slope at the ends is ~0.
  EXPECT_LT(systems::ease(Easing::ease_in_out, 1e-3f), 1e-5f);
  EXPECT_GT(systems::ease(Easing::ease_in_out, 1 - 1e-3f), 1 - 1e-5f);
}

// ---- angles <-> quaternions ------------------------------------------------

TEST(JointRotation, MatchesJointLocalMatrix) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-kPi, kPi);
  for (const JointDef& j : man()->model.joints) {
    for (int i = 0; i < 20; ++i) {
      const glm::vec3 a{u(rng), u(rng), u(rng)};
      const glm::mat3 r = glm::mat3_cast(systems::joint_rotation(a));
      const glm::mat4 m = systems::joint_local_matrix(j.centre, a);
      for (int c = 0; c < 3; ++c)
        for (int row = 0; row < 3; ++row) EXPECT_NEAR(r[c][row], m[c][row], 2e-6f) << j.name;
    }
  }
}

TEST(RotationAngles, RoundTripsRandomAnglesWithinTheMansLimits) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u01(0, 1), noise(-0.2f, 0.2f);
  int compared = 0;
  for (const JointDef& j : man()->model.joints) {
    for (int i = 0; i < 200; ++i) {
      const glm::vec3 a = j.min + glm::vec3(u01(rng), u01(rng), u01(rng)) * (j.max - j.min);
      const glm::quat q = systems::joint_rotation(a);
      // Near the angles they came from, they come back.
      const glm::vec3 back = systems::rotation_angles(q, a + glm::vec3(noise(rng), noise(rng), noise(rng)));
      expect_same_rotation(systems::joint_rotation(back), q);
      if (std::abs(std::cos(a.y)) > 1e-2f) {  // away from gimbal lock the angles are unique
        expect_vec_near(back, a, 2e-5f);
        ++compared;
      }
      // From anywhere, the rotation is right.
      expect_same_rotation(systems::joint_rotation(systems::rotation_angles(q, glm::vec3(0))), q);
    }
  }
  EXPECT_GT(compared, 3000);
}

TEST(RotationAngles, PicksTheBranchAndTurnNearest) {
  const glm::vec3 a{0.1f, 0.2f, 0.3f};
  const glm::quat q = systems::joint_rotation(a);
  expect_vec_near(systems::rotation_angles(q, {0, 0, 0}), a, 1e-6f);
  // ±2π on each axis.
  const float tau = 2 * kPi;
  expect_vec_near(systems::rotation_angles(q, {tau, -tau, 2 * tau}), a + glm::vec3(tau, -tau, 2 * tau), 1e-5f);
  // The other branch (π + rx, π − ry, π + rz).
  const glm::vec3 other{a.x + kPi, kPi - a.y, a.z + kPi};
  expect_vec_near(systems::rotation_angles(q, other + glm::vec3(0.1f)), other, 1e-5f);
  expect_same_rotation(systems::joint_rotation(other), q);
}

TEST(RotationAngles, GimbalLockKeepsRxNearTheGuide) {
  // ry = π/2: only rx + rz is determined.
  const glm::quat q = systems::joint_rotation({0.3f, kPi / 2, 0.2f});
  const glm::vec3 a = systems::rotation_angles(q, {0.3f, 1.5f, 0.2f});
  expect_vec_near(a, {0.3f, kPi / 2, 0.2f}, 1e-5f);
  const glm::vec3 b = systems::rotation_angles(q, {1.0f, 1.5f, 0.0f});
  EXPECT_NEAR(b.x, 1.0f, 1e-6f);
  EXPECT_NEAR(b.x + b.z, 0.5f, 1e-5f);
  expect_same_rotation(systems::joint_rotation(b), q);
  // ry = −π/2: only rz − rx is determined.
  const glm::quat q2 = systems::joint_rotation({0.3f, -kPi / 2, 0.2f});
  const glm::vec3 c = systems::rotation_angles(q2, {-0.4f, -1.5f, 0.0f});
  EXPECT_NEAR(c.x, -0.4f, 1e-6f);
  EXPECT_NEAR(c.z - c.x, -0.1f, 1e-5f);
  expect_same_rotation(systems::joint_rotation(c), q2);
}

// Sweeps `axis` of `base` over [centre − 0.5, centre + 0.5] and checks the decomposed
// angles, each guided by the previous ones, never jump.
void sweep(glm::vec3 base, int axis, float centre) {
  const float step = 1e-2f;
  glm::vec3 in = base;
  in[axis] = centre - 0.5f;
  glm::vec3 prev = in;
  float worst = 0;
  for (int i = 0; i <= 100; ++i) {
    in[axis] = centre - 0.5f + step * float(i);
    const glm::quat q = systems::joint_rotation(in);
    const glm::vec3 out = systems::rotation_angles(q, prev);
    expect_same_rotation(systems::joint_rotation(out), q);
    worst = std::max(worst, glm::length(out - prev));
    prev = out;
  }
  EXPECT_LE(worst, 1.5f * step) << "axis " << axis << " through " << centre;
}

TEST(RotationAngles, ContinuousThroughPiOnEachAxisAndThroughGimbalLock) {
  for (int axis = 0; axis < 3; ++axis) {
    sweep({0, 0, 0}, axis, kPi);
    sweep({0, 0, 0}, axis, -kPi);
    sweep({0.3f, 0.2f, -0.4f}, axis, kPi);
  }
  sweep({0.3f, 0, 0.2f}, 1, kPi / 2);   // ry through +π/2 ...
  sweep({0.3f, 0, 0.2f}, 1, -kPi / 2);  // ... and −π/2
}

// ---- interpolation ----------------------------------------------------------

TEST(InterpolateJoint, EndPointsAreExact) {
  const glm::vec3 from{0.3f, -0.2f, 3.0f}, to{-1.0f, 0.4f, -3.0f};
  for (Interpolation how : {Interpolation::euler_linear, Interpolation::quaternion}) {
    EXPECT_EQ(systems::interpolate_joint(from, to, 0, how), from);
    EXPECT_EQ(systems::interpolate_joint(from, to, 1, how), to);
    EXPECT_EQ(systems::interpolate_joint(from, to, -1, how), from);
    EXPECT_EQ(systems::interpolate_joint(from, to, 2, how), to);
  }
}

TEST(InterpolateJoint, MidpointsOfTheWalkPoses) {
  const auto w1 = man_pose("walk1"), w2 = man_pose("walk2"), th = man_pose("throw");
  for (const auto& [a, b] : {std::pair{w1, w2}, std::pair{w1, th}}) {
    for (std::size_t j = 0; j < a->angles.size(); ++j) {
      const glm::vec3 from = a->angles[j], to = b->angles[j];
      expect_vec_near(systems::interpolate_joint(from, to, 0.5f, Interpolation::euler_linear), (from + to) * 0.5f,
                      1e-6f);
      glm::quat qa = systems::joint_rotation(from), qb = systems::joint_rotation(to);
      const glm::vec3 mid = systems::interpolate_joint(from, to, 0.5f, Interpolation::quaternion);
      expect_same_rotation(systems::joint_rotation(mid), glm::slerp(qa, qb, 0.5f));
      // Single-axis rotations (most of a walk) slerp to the plain average.
      if ((from.y == 0 && from.z == 0 && to.y == 0 && to.z == 0)) expect_vec_near(mid, (from + to) * 0.5f, 1e-5f);
    }
  }
}

TEST(InterpolateJoint, QuaternionTakesTheShortWayRoundPi) {
  const glm::vec3 from{0, 0, 3.1f}, to{0, 0, -3.1f};
  const glm::quat qa = systems::joint_rotation(from);
  const float arc = 2 * kPi - 6.2f;  // 0.083 rad the short way
  for (int i = 0; i <= 100; ++i) {
    const float t = float(i) / 100;
    const glm::vec3 a = systems::interpolate_joint(from, to, t, Interpolation::quaternion);
    EXPECT_NEAR(a.x, 0, 1e-5f);
    EXPECT_NEAR(a.y, 0, 1e-5f);
    EXPECT_GT(std::abs(a.z), 3.1f - 1e-4f) << "t " << t;
    EXPECT_LT(std::abs(a.z), kPi + 1e-4f) << "t " << t;
    EXPECT_NEAR(angle_between(systems::joint_rotation(a), qa), arc * t, 1e-3f) << "t " << t;
  }
  // The Euler path goes the long way, through 0.
  expect_vec_near(systems::interpolate_joint(from, to, 0.5f, Interpolation::euler_linear), glm::vec3(0), 1e-6f);
}

TEST(InterpolateJoint, QuaternionPathIsContinuousBetweenPostures) {
  const auto w1 = man_pose("walk1"), th = man_pose("throw");
  for (std::size_t j = 0; j < w1->angles.size(); ++j) {
    glm::vec3 prev = w1->angles[j];
    const float total = glm::length(th->angles[j] - w1->angles[j]);
    for (int i = 1; i <= 100; ++i) {
      const glm::vec3 a = systems::interpolate_joint(w1->angles[j], th->angles[j], float(i) / 100,
                                                     Interpolation::quaternion);
      EXPECT_LE(glm::length(a - prev), 2 * total / 100 + 1e-5f) << man()->model.joints[j].name << " step " << i;
      prev = a;
    }
  }
}

TEST(InterpolatePose, PerJointAndSizeChecked) {
  const auto w1 = man_pose("walk1"), w2 = man_pose("walk2");
  std::vector<glm::vec3> out(w1->angles.size());
  systems::interpolate_pose(w1->angles, w2->angles, 0.25f, Interpolation::quaternion, out);
  for (std::size_t j = 0; j < out.size(); ++j)
    EXPECT_EQ(out[j], systems::interpolate_joint(w1->angles[j], w2->angles[j], 0.25f, Interpolation::quaternion));
  std::vector<glm::vec3> small(3);
  EXPECT_THROW(systems::interpolate_pose(w1->angles, small, 0.5f, Interpolation::euler_linear, out),
               std::invalid_argument);
  EXPECT_THROW(systems::interpolate_pose(w1->angles, w2->angles, 0.5f, Interpolation::euler_linear, small),
               std::invalid_argument);
}

// ---- make_pose --------------------------------------------------------------

TEST(MakePose, MasksTheListedJointsAndRejectsUnknownOnes) {
  const BodyModel& body = man()->model;
  const Posture walk1 = io::read_posture(data("walk1.pos"), &body);
  const auto full = systems::make_pose(body, walk1);
  EXPECT_EQ(full->name, "walk1");
  ASSERT_EQ(full->angles.size(), body.joints.size());
  ASSERT_EQ(full->mask.size(), body.joints.size());
  for (const JointAngles& ja : walk1.joints) {
    const auto j = static_cast<std::size_t>(body.find_joint(ja.joint));
    EXPECT_EQ(full->angles[j], ja.angles);
    EXPECT_EQ(full->mask[j], 1);
  }

  const auto legs = systems::make_pose(body, only(walk1, {"Left_Thigh", "Right_Shin"}, "legs"));
  for (std::size_t j = 0; j < body.joints.size(); ++j) {
    const bool set = body.joints[j].name == "Left_Thigh" || body.joints[j].name == "Right_Shin";
    EXPECT_EQ(legs->mask[j], set ? 1 : 0) << body.joints[j].name;
    if (!set) {
      EXPECT_EQ(legs->angles[j], glm::vec3(0));
    }
  }

  Posture bad{"wag", {{"Tail", {0.1f, 0, 0}}}};
  try {
    systems::make_pose(body, bad);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wag"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Tail"), std::string::npos) << e.what();
  }
}

// ---- play_clip and keyframe_system ------------------------------------------

TEST(PlayClip, StartsFromTheCurrentJointsAndRejectsBadInput) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man());
  const auto& joints = s.w.get<Person>(p).joints;
  s.w.get<Joint>(joints[3]).angles = {0.1f, 0.2f, 0.0f};
  systems::play_clip(s.w, p, walk_clip(false), Interpolation::euler_linear, 2);
  const KeyframePlayer& pl = s.w.get<KeyframePlayer>(p);
  ASSERT_EQ(pl.start.size(), joints.size());
  EXPECT_EQ(pl.start[3], glm::vec3(0.1f, 0.2f, 0.0f));
  EXPECT_EQ(pl.start[0], glm::vec3(0));
  EXPECT_EQ(pl.interpolation, Interpolation::euler_linear);
  EXPECT_EQ(pl.speed, 2.0f);
  EXPECT_EQ(pl.time, 0.0f);
  EXPECT_EQ(pl.key, 0u);
  EXPECT_FALSE(pl.finished);

  EXPECT_THROW(systems::play_clip(s.w, joints[0], walk_clip(false)), ecs::Error);
  EXPECT_THROW(systems::play_clip(s.w, p, nullptr), std::invalid_argument);
  auto empty = std::make_shared<KeyframeClip>();
  empty->name = "nothing";
  try {
    systems::play_clip(s.w, p, empty);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nothing"), std::string::npos) << e.what();
  }
  auto wrong = std::make_shared<KeyframeClip>();
  auto small = std::make_shared<PoseKey>();
  small->name = "three";
  small->angles.resize(3);
  small->mask.resize(3, 1);
  wrong->keys.push_back({small, 0.5f, Easing::linear});
  EXPECT_THROW(systems::play_clip(s.w, p, wrong), std::invalid_argument);
  auto negative = std::make_shared<KeyframeClip>(*walk_clip(false));
  negative->keys[1].duration = -1;
  EXPECT_THROW(systems::play_clip(s.w, p, negative), std::invalid_argument);
  EXPECT_THROW(systems::play_clip(s.w, p, walk_clip(false), Interpolation::quaternion, -1), std::invalid_argument);
  // The player that was there is unchanged by the refused calls.
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).speed, 2.0f);
}

class KeyframeSystem : public ::testing::TestWithParam<Interpolation> {};

TEST_P(KeyframeSystem, PlaysRestToWalk1ToWalk2) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man());
  const auto clip = walk_clip(false);
  const PoseKey& w1 = *clip->keys[0].pose;
  const PoseKey& w2 = *clip->keys[1].pose;
  const std::size_t n = w1.angles.size();
  systems::play_clip(s.w, p, clip, GetParam());

  s.step(15);  // a quarter: halfway from rest to walk1
  for (std::size_t j = 0; j < n; ++j) {
    const glm::vec3 a = s.angles(p, j);
    if (GetParam() == Interpolation::euler_linear) expect_vec_near(a, w1.angles[j] * 0.5f, 1e-5f);
    expect_same_rotation(systems::joint_rotation(a),
                         glm::slerp(glm::quat(1, 0, 0, 0), systems::joint_rotation(w1.angles[j]), 0.5f), 1e-5f);
  }
  s.step(15);  // exactly the first duration
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).key, 1u);
  for (std::size_t j = 0; j < n; ++j) expect_vec_near(s.angles(p, j), w1.angles[j], 1e-5f);
  s.step(15);  // halfway to walk2: every angle between the two poses
  for (std::size_t j = 0; j < n; ++j) {
    const glm::vec3 a = s.angles(p, j);
    const glm::vec3 lo = glm::min(w1.angles[j], w2.angles[j]), hi = glm::max(w1.angles[j], w2.angles[j]);
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(a[c], lo[c] - 1e-5f) << man()->model.joints[j].name;
      EXPECT_LE(a[c], hi[c] + 1e-5f) << man()->model.joints[j].name;
    }
    expect_same_rotation(systems::joint_rotation(a),
                         glm::slerp(systems::joint_rotation(w1.angles[j]), systems::joint_rotation(w2.angles[j]), 0.5f),
                         1e-5f);
  }
  EXPECT_FALSE(s.w.get<KeyframePlayer>(p).finished);
  s.step(15);  // the end
  for (std::size_t j = 0; j < n; ++j) expect_vec_near(s.angles(p, j), w2.angles[j], 1e-5f);
  s.step(30);  // past the end: hold walk2
  const KeyframePlayer& pl = s.w.get<KeyframePlayer>(p);
  EXPECT_TRUE(pl.finished);
  EXPECT_EQ(pl.key, 1u);
  for (std::size_t j = 0; j < n; ++j) EXPECT_EQ(s.angles(p, j), w2.angles[j]);
}

TEST_P(KeyframeSystem, LoopingWrapsFromTheLastKeyToTheFirst) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man());
  const auto clip = walk_clip(true);
  const PoseKey& w1 = *clip->keys[0].pose;
  const PoseKey& w2 = *clip->keys[1].pose;
  const std::size_t n = w1.angles.size();
  systems::play_clip(s.w, p, clip, GetParam());
  s.step(60);  // one whole pass: at walk2, about to approach walk1 again
  for (std::size_t j = 0; j < n; ++j) expect_vec_near(s.angles(p, j), w2.angles[j], 1e-5f);
  s.step(15);  // halfway from walk2 back to walk1 (not from the rest pose)
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).key, 0u);
  for (std::size_t j = 0; j < n; ++j)
    expect_same_rotation(systems::joint_rotation(s.angles(p, j)),
                         glm::slerp(systems::joint_rotation(w2.angles[j]), systems::joint_rotation(w1.angles[j]), 0.5f),
                         1e-5f);
  s.step(15);
  for (std::size_t j = 0; j < n; ++j) expect_vec_near(s.angles(p, j), w1.angles[j], 1e-4f);
  // Ten minutes later it is still a walk, never finished, its clock stays small
  // and has not drifted: 601.75 s is halfway from walk1 to walk2.
  s.step(60 * 600 + 15);
  const KeyframePlayer& pl = s.w.get<KeyframePlayer>(p);
  EXPECT_FALSE(pl.finished);
  EXPECT_GE(pl.time, 1.0f);
  EXPECT_LT(pl.time, 2.0f);
  EXPECT_EQ(pl.key, 1u);
  for (std::size_t j = 0; j < n; ++j) {
    const glm::quat mid = glm::slerp(systems::joint_rotation(w1.angles[j]), systems::joint_rotation(w2.angles[j]),
                                     0.5f);
    EXPECT_LT(angle_between(systems::joint_rotation(s.angles(p, j)), mid), 2e-3f) << man()->model.joints[j].name;
  }
}

TEST_P(KeyframeSystem, WritesOnlyMaskedJointsWithinLimits) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man());
  const BodyModel& body = man()->model;
  const Posture walk1 = io::read_posture(data("walk1.pos"), &body);
  // The arms only, and a Left_Forearm beyond its limits (it bends one way, 0 .. −2.6).
  Posture arms = only(walk1, {"Left_Shoulder", "Right_Shoulder", "Left_Forearm"}, "arms");
  for (JointAngles& ja : arms.joints)
    if (ja.joint == "Left_Forearm") ja.angles = {1.0f, 0, 0};
  auto clip = std::make_shared<KeyframeClip>();
  clip->name = "arms";
  clip->keys = {{systems::make_pose(body, arms), 0.5f, Easing::ease_in_out}};
  const std::size_t thigh = static_cast<std::size_t>(body.find_joint("Left_Thigh"));
  const std::size_t forearm = static_cast<std::size_t>(body.find_joint("Left_Forearm"));
  const std::size_t shoulder = static_cast<std::size_t>(body.find_joint("Left_Shoulder"));
  s.w.get<Joint>(s.w.get<Person>(p).joints[thigh]).angles = {-0.3f, 0, 0};
  systems::play_clip(s.w, p, clip, GetParam());
  for (int i = 0; i < 40; ++i) {
    s.step();
    EXPECT_EQ(s.angles(p, thigh), glm::vec3(-0.3f, 0, 0));
    for (std::size_t j = 0; j < body.joints.size(); ++j) {
      const glm::vec3 a = s.angles(p, j);
      for (int c = 0; c < 3; ++c) {
        EXPECT_GE(a[c], body.joints[j].min[c]) << body.joints[j].name;
        EXPECT_LE(a[c], body.joints[j].max[c]) << body.joints[j].name;
      }
    }
  }
  EXPECT_TRUE(s.w.get<KeyframePlayer>(p).finished);
  EXPECT_EQ(s.angles(p, forearm), glm::vec3(0));  // clamped to its max
  EXPECT_EQ(s.angles(p, shoulder), walk1.joints[6].angles);
}

INSTANTIATE_TEST_SUITE_P(BothInterpolations, KeyframeSystem,
                         ::testing::Values(Interpolation::euler_linear, Interpolation::quaternion),
                         [](const auto& info) {
                           return info.param == Interpolation::quaternion ? std::string("quaternion")
                                                                          : std::string("euler_linear");
                         });

TEST(KeyframeSystemKeys, ZeroDurationJumpsAndUnsetJointsCarryOver) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man());
  const BodyModel& body = man()->model;
  const Posture walk1 = io::read_posture(data("walk1.pos"), &body);
  const Posture throw_ = io::read_posture(data("throw.pos"), &body);
  const std::size_t shoulder = static_cast<std::size_t>(body.find_joint("Right_Shoulder"));
  const std::size_t thigh = static_cast<std::size_t>(body.find_joint("Left_Thigh"));
  auto clip = std::make_shared<KeyframeClip>();
  clip->name = "jump, legs, arm";
  clip->keys = {
      {systems::make_pose(body, only(walk1, {"Right_Shoulder"}, "arm1")), 0.0f, Easing::linear},  // a jump
      {systems::make_pose(body, only(walk1, {"Left_Thigh"}, "legs")), 0.5f, Easing::linear},
      {systems::make_pose(body, only(throw_, {"Right_Shoulder"}, "arm2")), 0.5f, Easing::linear},
  };
  systems::play_clip(s.w, p, clip, Interpolation::quaternion);
  s.step();
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).key, 1u);
  EXPECT_EQ(s.angles(p, shoulder), walk1.joints[10].angles);  // jumped there on the first step
  s.step(29);
  expect_vec_near(s.angles(p, thigh), walk1.joints[13].angles, 1e-5f);
  // The arm leaves from where key 0 put it, not from the start pose: no jump.
  s.step();
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).key, 2u);
  EXPECT_LT(glm::length(s.angles(p, shoulder) - walk1.joints[10].angles), 0.1f);
  s.step(30);
  expect_vec_near(s.angles(p, shoulder), throw_.joints[10].angles, 1e-5f);
}

TEST(KeyframeSystemKeys, SchedulerRunsManyPersonsInParallelLikeOneByOne) {
  ecs::World a;
  Stage b;
  std::vector<ecs::Entity> pa, pb;
  for (int i = 0; i < 40; ++i) {
    pa.push_back(systems::spawn_person(a, man()));
    pb.push_back(systems::spawn_person(b.w, man()));
    const float speed = 0.5f + 0.05f * float(i);
    systems::play_clip(a, pa.back(), walk_clip(true, Easing::ease_in_out), Interpolation::quaternion, speed);
    systems::play_clip(b.w, pb.back(), walk_clip(true, Easing::ease_in_out), Interpolation::quaternion, speed);
  }
  ecs::Scheduler::Options o;
  o.threads = 2;
  ecs::Scheduler sched(o);
  sched.add("keyframes", ecs::Stage::Update, systems::keyframe_system);
  a.emplace_resource<ecs::Time>().dt = kDt;
  for (int step = 0; step < 50; ++step) {
    sched.run_stage(a, ecs::Stage::Update);
    b.step();
  }
  for (std::size_t i = 0; i < pa.size(); ++i)
    for (std::size_t j = 0; j < man()->model.joints.size(); ++j)
      EXPECT_EQ(a.get<Joint>(a.get<Person>(pa[i]).joints[j]).angles, b.angles(pb[i], j));
}

TEST(KeyframeSystemKeys, SpeedHandAddedPlayersAndBadClips) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man());
  const auto clip = walk_clip(false);
  const PoseKey& w1 = *clip->keys[0].pose;
  systems::play_clip(s.w, p, clip, Interpolation::quaternion, 2);
  s.step(15);  // double speed: walk1 after a quarter second
  for (std::size_t j = 0; j < w1.angles.size(); ++j) expect_vec_near(s.angles(p, j), w1.angles[j], 1e-5f);

  // A player put on by hand (no start) leaves from where the joints are.
  const ecs::Entity q = systems::spawn_person(s.w, man());
  const std::size_t thigh = static_cast<std::size_t>(man()->model.find_joint("Left_Thigh"));
  s.w.get<Joint>(s.w.get<Person>(q).joints[thigh]).angles = {-0.8f, 0, 0};
  KeyframePlayer hand;
  hand.clip = clip;
  hand.interpolation = Interpolation::euler_linear;
  s.w.add<KeyframePlayer>(q, hand);
  s.step();
  const KeyframePlayer& pl = s.w.get<KeyframePlayer>(q);
  ASSERT_EQ(pl.start.size(), man()->model.joints.size());
  EXPECT_EQ(pl.start[thigh], glm::vec3(-0.8f, 0, 0));
  expect_vec_near(s.angles(q, thigh), glm::vec3(-0.8f, 0, 0) + (w1.angles[thigh] - glm::vec3(-0.8f, 0, 0)) / 30.0f,
                  1e-5f);

  // A clip broken behind play_clip's back is refused by the system, not played.
  auto broken = std::make_shared<KeyframeClip>(*clip);
  broken->keys.clear();
  s.w.get<KeyframePlayer>(q).clip = broken;
  EXPECT_THROW(s.step(), ecs::Error);
}

namespace {

// keyframe_system, then root_motion_system, as the posing plugin runs them.
void step_with_root(Stage& s, int n = 1) {
  for (int i = 0; i < n; ++i) {
    s.step();
    systems::root_motion_system(ecs::Query<KeyframePlayer, RootTransform>(s.w, nullptr));
  }
}

// Three keys of the walk poses with root motion: 1 m forwards along the clip's +x
// (its own frame starts at (2, 0.1, 3), heading 0.5) and a quarter turn.
std::shared_ptr<KeyframeClip> moving_clip(bool loop) {
  auto clip = std::make_shared<KeyframeClip>();
  clip->name = "moving";
  clip->keys = {{man_pose("walk1"), 0.5f, Easing::linear},
                {man_pose("walk2"), 0.5f, Easing::linear},
                {man_pose("walk1"), 0.5f, Easing::linear}};
  clip->root = {{{2, 0.1f, 3}, 0.5f}, {{2.5f, 0.1f, 3}, 0.5f + kPi / 4}, {{3, 0.1f, 3}, 0.5f + kPi / 2}};
  clip->loop = loop;
  return clip;
}

}  // namespace

TEST(RootMotion, TheClipIsLaidDownWhereThePersonStands) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man(), RootTransform{{5, 0, -1}, 1.0f});
  systems::play_clip(s.w, p, moving_clip(false));
  // Through key 0 only the height moves: from the floor to the clip's 0.1 m.
  step_with_root(s, 15);
  RootTransform r = s.w.get<RootTransform>(p);
  EXPECT_NEAR(r.translation.x, 5, 1e-5);
  EXPECT_NEAR(r.translation.z, -1, 1e-5);
  EXPECT_NEAR(r.translation.y, 0.05, 1e-3);
  EXPECT_NEAR(r.heading, 1.0f, 1e-5);
  step_with_root(s, 120);
  r = s.w.get<RootTransform>(p);
  // The clip moved 1 m along its +x; its frame is turned by 1.0 − 0.5 = 0.5 rad, so
  // that metre is RotY(0.5)·(1, 0, 0) = (cos 0.5, 0, −sin 0.5) in the world.
  EXPECT_NEAR(r.translation.x, 5 + std::cos(0.5f), 1e-4);
  EXPECT_NEAR(r.translation.z, -1 - std::sin(0.5f), 1e-4);
  EXPECT_NEAR(r.translation.y, 0.1f, 1e-5);
  EXPECT_NEAR(r.heading, 1.0f + kPi / 2, 1e-4);
  EXPECT_TRUE(s.w.get<KeyframePlayer>(p).finished);
}

TEST(RootMotion, ALoopGoesOnFromWhereItsLastPassEnded) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man(), RootTransform{{0, 0, 0}, 0.5f});
  systems::play_clip(s.w, p, moving_clip(true));
  // One pass is 1.5 s; after each, the next starts at the last key's place and
  // heading. Two and a half passes and a bit: the body has turned 2 × 90° at the
  // pass ends and moved 1 m in each of the two directions the passes faced.
  step_with_root(s, 90);  // the first pass: key 0 (the blend) then the metre
  RootTransform r = s.w.get<RootTransform>(p);
  EXPECT_NEAR(r.translation.x, 1, 1e-3);
  EXPECT_NEAR(r.translation.z, 0, 1e-3);
  step_with_root(s, 90);  // the second: its key 0 holds still, then a metre along −z
  r = s.w.get<RootTransform>(p);
  EXPECT_NEAR(r.translation.x, 1, 1e-3);
  EXPECT_NEAR(r.translation.z, -1, 1e-3);
  EXPECT_NEAR(wrap_angle(r.heading - (0.5f + kPi)), 0, 1e-3);
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).root_pass, 1u);
  step_with_root(s, 90);
  EXPECT_EQ(s.w.get<KeyframePlayer>(p).root_pass, 2u);
  r = s.w.get<RootTransform>(p);
  EXPECT_NEAR(r.translation.x, 0, 1e-3);
  EXPECT_NEAR(r.translation.z, -1, 1e-3);
}

TEST(RootMotion, AClipWithoutItLeavesTheRootAloneAndBadRootKeysAreRefused) {
  Stage s;
  const ecs::Entity p = systems::spawn_person(s.w, man(), RootTransform{{1, 0, 2}, 0.3f});
  systems::play_clip(s.w, p, walk_clip(true));
  step_with_root(s, 100);
  const RootTransform r = s.w.get<RootTransform>(p);
  EXPECT_EQ(r.translation, glm::vec3(1, 0, 2));
  EXPECT_EQ(r.heading, 0.3f);
  auto bad = moving_clip(false);
  bad->root.pop_back();
  EXPECT_THROW(systems::play_clip(s.w, p, bad), std::invalid_argument);
  bad = moving_clip(false);
  bad->root[1].heading = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(systems::play_clip(s.w, p, bad), std::invalid_argument);
}
