// Keyframe interpolation (dissertation, Design §4.3) and the system that plays
// KeyframePlayer clips onto a person's joints.
//
// Two interpolations of a joint's angles (rx, ry, rz), applied as Rx·Ry·Rz:
// * euler_linear: each angle moves linearly, the dissertation's R + t·D. Cheap, but
//   a rotation through large angles on two axes can wander off the direct path.
// * quaternion (default): the rotations are converted to unit quaternions and
//   slerped along the shorter arc, then converted back to angles on the branch
//   nearest the previous angles, so nothing jumps by 2π at ±π.
// Either way the eased fraction ease(easing, t) is used, and the result is clamped
// to the joint's limits by whoever writes it to a Joint (Joint::set_angles).
#pragma once
#include <memory>
#include <span>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "components/body_model.hpp"
#include "components/joint.hpp"
#include "components/keyframe.hpp"
#include "components/person.hpp"
#include "components/posture.hpp"
#include "ecs/resources.hpp"
#include "ecs/system.hpp"

namespace simhuman::systems {

/// The eased fraction for t (clamped to [0, 1]); ease(e, 0) = 0, ease(e, 1) = 1.
float ease(Easing e, float t);

/// The unit quaternion of Rx(a.x)·Ry(a.y)·Rz(a.z).
glm::quat joint_rotation(glm::vec3 angles);
/// Angles (rx, ry, rz) with joint_rotation(angles) == q, choosing among the
/// equivalent solutions (±2π on any axis, and the (π + rx, π − ry, π + rz) branch)
/// the one nearest `near`, so a sequence of rotations gives continuous angles.
glm::vec3 rotation_angles(const glm::quat& q, glm::vec3 near);

/// One joint at fraction t ∈ [0, 1] (already eased or not: this does not ease).
glm::vec3 interpolate_joint(glm::vec3 from, glm::vec3 to, float t, Interpolation how);

/// A whole pose: out[i] = interpolate_joint(from[i], to[i], t, how) for every i.
/// Throws std::invalid_argument on mismatched sizes.
void interpolate_pose(std::span<const glm::vec3> from, std::span<const glm::vec3> to, float t, Interpolation how,
                      std::span<glm::vec3> out);

/// A posture as a PoseKey of `body`: the listed joints set (mask 1), the rest 0.
/// Throws std::invalid_argument naming the posture and the joint when it lists a
/// joint the body does not have.
std::shared_ptr<const PoseKey> make_pose(const BodyModel& body, const Posture& posture);

/// Starts (or restarts) `clip` on a person: gives it a KeyframePlayer that begins
/// from the joints' current angles. Throws ecs::Error if the entity is not a person.
void play_clip(ecs::World& w, ecs::Entity person, std::shared_ptr<const KeyframeClip> clip,
               Interpolation how = Interpolation::quaternion, float speed = 1);

/// Advances every player by the step's dt and writes the interpolated angles of the
/// joints its current key sets (clamped to their limits). A finished, non-looping
/// clip holds its last pose (the player stays, with finished = true).
void keyframe_system(ecs::Query<const Person, KeyframePlayer> players, ecs::Query<Joint> joints,
                     ecs::Res<const ecs::Time> time);

}  // namespace simhuman::systems
