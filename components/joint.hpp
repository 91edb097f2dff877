// Per-human joint state. Each joint of a person is an entity holding a Joint; its
// parent joint is its ECS parent (World::parent), the root joint's parent is the
// person entity, so World::hierarchy_order visits a person, then its joints from the
// root down. The joint's name, rest centre and mesh come from the shared BodyAsset.
#pragma once
#include <cstdint>
#include <string_view>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "ecs/entity.hpp"

namespace simhuman {

struct Joint {
  std::string_view name;        ///< points into the person's BodyAsset (alive while the Person is)
  ecs::Entity person;           ///< the person entity this joint belongs to
  std::uint16_t index = 0;      ///< index into BodyModel::joints (parents precede children)
  std::int16_t mesh = -1;       ///< index into BodyModel::meshes of the segment it moves; -1 none
  glm::vec3 centre{0.0f};       ///< centre of rotation, model space (rest pose), metres
  glm::vec3 angles{0.0f};       ///< rotation about x, y, z, radians; applied as Rx·Ry·Rz about centre
  glm::vec3 min{0.0f};          ///< lower limits about x, y, z, radians
  glm::vec3 max{0.0f};          ///< upper limits about x, y, z, radians
  bool fixed = false;           ///< held still by the person's joint level of detail

  /// Sets the angles clamped to the limits; a fixed joint keeps its angles.
  /// Returns false if anything was clamped or the joint is fixed.
  bool set_angles(glm::vec3 a) {
    if (fixed) return false;
    const glm::vec3 c = glm::clamp(a, min, max);
    angles = c;
    return c == a;
  }
};

}  // namespace simhuman
