// Motion capture as it is in a BVH file (io/bvh_file.hpp): a skeleton of named
// joints with offsets and channels, and one row of channel values per frame. Shared
// and immutable, like a BodyModel; systems/mocap.hpp retargets it onto a body.
//
// BVH's conventions, kept as the file has them: lengths in the file's own units
// (centimetres, inches, or a database's units: the retargeting scales by the
// legs, docs/mocap.md), angles in degrees. A joint's local transform is
// T(offset + its position channels) · R, where R is the product of its rotation
// channels in the order the file lists them (Zrotation Yrotation Xrotation gives
// Rz·Ry·Rx), each a right-hand rotation about the parent's axis; a joint's global
// transform is its parent's times its local one.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace simhuman {

/// One channel of a BVH joint: a translation along, or a rotation about, an axis.
enum class BvhChannel : std::uint8_t { x_position, y_position, z_position, x_rotation, y_rotation, z_rotation };

struct BvhJoint {
  std::string name;                  ///< as in the file (unique within it)
  int parent = -1;                   ///< index into BvhMotion::joints; -1 for the root
  glm::vec3 offset{0.0f};            ///< from the parent joint, file units
  std::vector<BvhChannel> channels;  ///< in file order, at most one of each kind
  std::uint32_t first_channel = 0;   ///< where this joint's values start in a frame's row
  bool has_end_site = false;         ///< the joint ends its chain ("End Site")
  glm::vec3 end_site{0.0f};          ///< the End Site's offset from this joint, file units
  friend bool operator==(const BvhJoint&, const BvhJoint&) = default;
};

struct BvhMotion {
  std::vector<BvhJoint> joints;  ///< file order: the root first, parents before children
  std::uint32_t channels = 0;    ///< values per frame (the joints' channels in order)
  std::uint32_t frames = 0;
  double frame_time = 0;  ///< seconds per frame, > 0
  /// frames × channels values, a frame's row at a time: positions in file units,
  /// rotations in degrees.
  std::vector<float> values;

  float value(std::size_t frame, std::size_t channel) const { return values[frame * channels + channel]; }
  /// Index of the joint with that name, or -1.
  int find_joint(const std::string& n) const {
    for (std::size_t i = 0; i < joints.size(); ++i)
      if (joints[i].name == n) return static_cast<int>(i);
    return -1;
  }
  friend bool operator==(const BvhMotion&, const BvhMotion&) = default;
};

/// One line of a joint map: which capture joint drives a body joint
/// (io/joint_map_file.hpp reads them; systems/mocap.hpp guesses them).
struct JointMapEntry {
  std::string body;     ///< a joint of the body
  std::string capture;  ///< a joint of the capture; empty: the body joint follows its parent
  friend bool operator==(const JointMapEntry&, const JointMapEntry&) = default;
};

}  // namespace simhuman
