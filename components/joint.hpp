// Per-human joint state. Each joint of a person is an entity holding a Joint; its
// parent joint is its ECS parent (World::parent), the root joint's parent is the
// person entity, so World::hierarchy_order visits a person, then its joints from the
// root down. The joint's name, rest centre and mesh come from the shared BodyAsset.
//
// ## Rotation convention
//
// The contract every system relies on (skeleton, skinning, walk, reach, keyframes,
// postures and joint limits, the body generator).
//
// Model space: metres, +Y up, the body faces +Z, so the body's left is +X; the rest
// pose (all angles zero) is the H-Anim default pose, arms hanging along the body.
// A joint's centre is its centre of rotation in model space, in the rest pose.
//
// A joint's angles (rx, ry, rz) rotate its segment and all descendants about the
// joint centre c by M = T(c) · Rx(rx) · Ry(ry) · Rz(rz) · T(−c) (the dissertation's
// Implementation §5.2 order), each R the right-hand-rule rotation about the fixed
// model axis (glm::rotate with a positive angle; note that the dissertation's own
// glRotatef calls negate the angles, i.e. its signs are the opposite). Joint
// frames are the model axes in the rest pose: x = flexion/extension (sagittal
// plane), y = axial rotation (twist about the vertical), z = abduction/adduction
// or lateral bending (frontal plane). A joint's world matrix chains these from the
// root down (components/transform.hpp). What that means per joint:
//
// * segments that hang down (thigh, shin, upper arm, forearm, hand): +rx swings the
//   distal end backwards (−Z): hip and shoulder extension, knee flexion; −rx swings
//   it forwards: hip and shoulder flexion, elbow flexion. +rz swings the distal end
//   towards +X: abduction of a left limb, adduction of a right one.
// * segments that point up (Abdomen, Chest, Neck, Head): +rx bends forwards
//   (flexion), +rz bends to the body's right, +ry turns the front to the body's
//   left.
// * the foot (points forwards): +rx is plantarflexion (toes down), −rx
//   dorsiflexion; +rz everts the left foot and inverts the right one.
// * the hand, palm facing the thigh: rz is wrist flexion (towards the palm:
//   −rz on the left, +rz on the right) / extension, rx is radial (−rx, thumb side,
//   forwards) / ulnar (+rx) deviation, ry is forearm pronation/supination at the
//   Forearm joint (+ry supinates the left forearm, pronates the right one).
// * the collar (clavicle, points sideways): rz raises/lowers the shoulder
//   (+rz elevates the left one), ry protracts/retracts it.
//
// Joint limits (min, max) bound each angle separately, in the same axes and signs;
// a right-side joint's limits are the left's mirrored (z, and y where the motion is
// sided, change sign). The generated bodies' limits and their sources:
// io/bodygen_postures.cpp, docs/anthropometry.md §4.
#pragma once
#include <cstdint>
#include <string_view>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "ecs/entity.hpp"
#include "ecs/hash.hpp"

namespace simhuman {

struct Joint {
  std::string_view name;    ///< points into the person's BodyAsset (alive while the Person is)
  ecs::Entity person;       ///< the person entity this joint belongs to
  std::uint16_t index = 0;  ///< index into BodyModel::joints (parents precede children)
  std::int16_t mesh = -1;   ///< index into BodyModel::meshes of the segment it moves; -1 none
  glm::vec3 centre{0.0f};   ///< centre of rotation, model space (rest pose), metres
  glm::vec3 angles{0.0f};   ///< rotation about x, y, z, radians; applied as Rx·Ry·Rz about centre
  glm::vec3 min{0.0f};      ///< lower limits about x, y, z, radians
  glm::vec3 max{0.0f};      ///< upper limits about x, y, z, radians
  bool fixed = false;       ///< held still by the person's joint level of detail

  /// Sets the angles clamped to the limits; a fixed joint keeps its angles.
  /// Returns false if anything was clamped or the joint is fixed.
  bool set_angles(glm::vec3 a) {
    if (fixed) return false;
    const glm::vec3 c = glm::clamp(a, min, max);
    angles = c;
    return c == a;
  }
};

/// For World::hash: the joint's state by value (its name is a view into the body,
/// whose address differs from run to run; the name is hashed as text).
inline void hash_append(ecs::Hasher& h, const Joint& j) {
  h.str(j.name);
  h.u64(j.person.bits());
  h.u64((static_cast<std::uint64_t>(j.index) << 16) | static_cast<std::uint16_t>(j.mesh));
  h.bytes(&j.centre, sizeof(j.centre));
  h.bytes(&j.angles, sizeof(j.angles));
  h.bytes(&j.min, sizeof(j.min));
  h.bytes(&j.max, sizeof(j.max));
  h.u64(j.fixed ? 1 : 0);
}

}  // namespace simhuman
