// A posture: named rotation angles for (some of) a body's joints — a keyframe.
// Shared and immutable like BodyModel; applying one to a human writes its joints.
#pragma once
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace simhuman {

struct JointAngles {
  std::string joint;       ///< joint name, as in BodyModel::joints
  glm::vec3 angles{0.0f};  ///< rotation about x, y, z, radians
  friend bool operator==(const JointAngles&, const JointAngles&) = default;
};

struct Posture {
  std::string name;                 ///< e.g. "walk1"
  std::vector<JointAngles> joints;  ///< in file order; joints not listed keep their angles
  friend bool operator==(const Posture&, const Posture&) = default;
};

}  // namespace simhuman
