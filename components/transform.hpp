// Joint transforms, the output of the skeleton system (systems/skeleton.hpp).
//
// A joint's world matrix takes the rest-pose, model-space vertices of the joint's
// segment to world space: W = Root · M(root joint) · ... · M(joint), where a
// joint's local matrix is M = T(c)·Rx(rx)·Ry(ry)·Rz(rz)·T(−c) about its rest
// centre c (see components/joint.hpp for the rotation convention) and Root is the
// person's RootTransform, translate(translation)·rotateY(heading). Because the
// rest pose is the bind pose, W is also the joint's skinning matrix: no inverse
// bind matrices are needed.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace simhuman {

/// On each joint entity: its world matrix (rest-pose model space -> world space).
struct JointTransform {
  glm::mat4 world{1.0f};
};

/// The joint tree of one body as flat arrays, in BodyModel joint order (parents
/// first). Shared by every human of the body; built by systems::make_skeleton_layout.
struct SkeletonLayout {
  std::vector<std::int16_t> parents;  ///< parent joint index, -1 for a root; parents[i] < i
  /// One past joint i's last descendant. [i, subtree_end[i]) holds joint i's whole
  /// subtree (exactly the subtree in depth-first order, as bodies are loaded).
  std::vector<std::uint16_t> subtree_end;
  /// Every joint sorted by depth in the tree (stable): parents first, and
  /// consecutive joints mostly independent, for a full update that overlaps work.
  std::vector<std::uint16_t> level_order;
  std::vector<glm::vec3> centres;   ///< rest-pose rotation centres, model space, metres
  std::vector<glm::vec3> min, max;  ///< the body's joint limits, radians
  std::size_t size() const { return parents.size(); }
};

/// On each person entity (added by systems::attach_skeleton): the shared layout of
/// its body's joint tree. The per-joint results are the joints' JointTransforms.
struct Skeleton {
  std::shared_ptr<const SkeletonLayout> layout;
  std::uint64_t updates = 0;  ///< incremented by every full or partial update
  // Kept by the skeleton system: where this person's Joint and JointTransform
  // components sit in their storages' dense arrays when each set is contiguous
  // and in joint order (as spawn_person and attach_skeleton create them), valid
  // while those storages' versions are unchanged. Lets a tick skip the lookups.
  std::uint64_t joint_version = ~0ull, transform_version = ~0ull;
  std::uint32_t joint_base = 0, transform_base = 0;
  bool contiguous = false;
};

/// A skeleton's state as contiguous arrays in joint order, for code that works on
/// one skeleton outside the ECS (an IK solver's scratch copy, tools, tests).
struct SkeletonPose {
  std::vector<glm::vec3> angles;  ///< radians, one per joint
  std::vector<glm::mat4> world;   ///< one per joint, as JointTransform::world
};

}  // namespace simhuman
