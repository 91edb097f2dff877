// The skeleton transform system: joint angles -> joint world matrices.
//
// The core is SkeletonJob, a job over flat per-person arrays (parents, centres,
// angles) in joint order that writes a range [from, to) of world matrices, reading
// the already computed matrices of the parents outside the range. Joints are in
// parents-first depth-first order, so a joint's subtree is the contiguous range
// [j, layout.subtree_end[j]) and an IK solver that changed joints of one chain
// recomputes only that subtree.
//
// The ECS side: attach_skeleton gives a person a Skeleton (the shared layout) and
// each of its joints a JointTransform; update_skeletons gathers the Joint angles
// (clamped to each joint's limits) and runs the same kernel straight into the
// JointTransforms, one person at a time.
//
//   auto p = systems::spawn_person(w, body, RootTransform{{1, 0, 0}, 0.5f});
//   systems::attach_skeleton(w, p);
//   systems::update_skeletons(w);               // or schedule update_skeletons_system
//   glm::mat4 m = w.get<JointTransform>(w.get<Person>(p).joints[3]).world;
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "components/body_model.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/transform.hpp"
#include "ecs/system.hpp"
#include "ecs/world.hpp"

namespace simhuman::systems {

/// sin and cos of x (radians) by a polynomial after reduction to [−π/4, π/4]:
/// absolute error below 3e-7 for |x| <= 1e4 (tested against std::sin/cos).
void fast_sincos(float x, float& s, float& c);
/// fast_sincos over n values (vectorised by the compiler).
void fast_sincos(const float* x, float* s, float* c, std::size_t n);

/// translate(translation) · rotateY(heading).
glm::mat4 root_matrix(const RootTransform& root);
/// The reference local matrix T(c)·Rx(a.x)·Ry(a.y)·Rz(a.z)·T(−c), built with glm::rotate.
glm::mat4 joint_local_matrix(glm::vec3 centre, glm::vec3 angles);

/// The flat layout of a body's joint tree. Throws std::invalid_argument when the
/// joints are not parents-first or there are more than 32767.
std::shared_ptr<const SkeletonLayout> make_skeleton_layout(const BodyModel& model);

/// Local-to-world over flat arrays. Every span has one element per joint except
/// min/max, which are either empty (no clamping) or full.
struct SkeletonJob {
  std::span<const std::int16_t> parents;  ///< parents[i] < i; -1 = hangs from `root`
  std::span<const glm::vec3> centres;     ///< rest centres, model space
  std::span<const glm::vec3> angles;      ///< radians
  std::span<const glm::vec3> min, max;    ///< optional limits the angles are clamped to
  glm::mat4 root{1.0f};                   ///< model -> world (root_matrix of the person)
  std::span<glm::mat4> world;             ///< output; entries outside [from, to) are read, not written
  std::size_t from = 0;                   ///< first joint recomputed
  std::size_t to = SIZE_MAX;              ///< one past the last joint recomputed (clamped to the joint count)
  /// Throws std::invalid_argument on mismatched sizes or a parent that does not precede its child.
  void validate() const;
  /// Validates, then computes world[from .. to).
  void run() const;
};

/// Recomputes joints [from, to) of a flat pose from its `angles` (clamped to the
/// layout's limits; the clamped values are written back) under `root`. Throws
/// std::invalid_argument when the pose's sizes do not match the layout.
void compute_pose(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root, std::size_t from = 0,
                  std::size_t to = SIZE_MAX);

/// Gives the person a Skeleton (layout shared between persons of one BodyAsset
/// while any of them lives) and each of its joints a JointTransform, then computes
/// them. Idempotent. Throws ecs::Error if the entity is not a person.
void attach_skeleton(ecs::World& w, ecs::Entity person);
/// attach_skeleton for every person that has no Skeleton yet.
void attach_skeletons(ecs::World& w);

/// One tick of the system: for every person with a Skeleton, gather its joints'
/// angles (each clamped to that Joint's min/max), compute, write JointTransforms.
/// Persons are processed in parallel when the query has a thread pool.
void update_skeletons_system(ecs::Query<const Person, const RootTransform, Skeleton> persons,
                             ecs::Query<const Joint, JointTransform> joints);
/// The same over a whole world, single-threaded.
void update_skeletons(ecs::World& w);
/// One person's JointTransforms from its joints' angles, over the storages a typed
/// system reaches through its queries (Query::storage): for a system that moves
/// joints and needs the matrices again in the same step.
void update_person_skeleton(const Person& p, const RootTransform& r, Skeleton& s, const ecs::Storage<Joint>& joints,
                            ecs::Storage<JointTransform>& transforms);

/// A person's joint angles and fixed flags (Joint::fixed as 0/1), in joint order,
/// into `angles` and `fixed` (resized to the joint count): the working copy a system
/// edits before writing the angles back (the walker, the reach IK).
void gather_joints(const Person& person, const ecs::Query<Joint>& joints, std::vector<glm::vec3>& angles,
                   std::vector<std::uint8_t>& fixed);

/// Updates joints [from, to) of one person only (gather, compute, write back):
/// for an IK solver that changed the angles of a chain, pass the chain's first
/// joint and its subtree end. Throws ecs::Error if the person has no Skeleton.
void update_skeleton(ecs::World& w, ecs::Entity person, std::size_t from = 0, std::size_t to = SIZE_MAX);

}  // namespace simhuman::systems
