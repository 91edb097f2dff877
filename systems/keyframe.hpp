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
/// At gimbal lock (|cos ry| < 1e-5, where only rx ± rz is determined) rx = near.x and
/// rz takes the rest. Throws std::invalid_argument for a zero or non-finite q.
glm::vec3 rotation_angles(const glm::quat& q, glm::vec3 near);

/// One joint at fraction t ∈ [0, 1] (already eased or not: this does not ease).
/// Returns `from` exactly for t <= 0 and `to` exactly for t >= 1. The quaternion
/// result is decomposed nearest the Euler lerp, so across a segment it is continuous
/// as a rotation; its angles may still step by 2π where the short arc crosses ±π
/// (e.g. rz 3.1 -> −3.1 goes 3.1 … π, −π … −3.1).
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

/// The KeyframePlayer play_clip gives a person whose joints hold `start` (one angle
/// triple per joint), for a system that adds it through its commands; the clip is
/// not checked here (play_clip checks it).
KeyframePlayer make_player(std::shared_ptr<const KeyframeClip> clip, std::vector<glm::vec3> start,
                           Interpolation how = Interpolation::quaternion, float speed = 1);

/// Advances every player by the step's dt and writes the interpolated angles of the
/// joints its current key sets (clamped to their limits). A finished, non-looping
/// clip holds its last pose (the player stays, with finished = true).
///
/// A joint the current key sets leaves from the pose of the latest earlier key that
/// sets it (on a loop wrapping round to the keys of the previous pass), else from the
/// player's start, so partial-mask keys never make a joint jump. Keys passed within
/// one step (zero-duration keys, or keys shorter than dt·speed) are applied, once, to
/// their joints that the current key does not set. A player without a start (added
/// by hand rather than by play_clip) takes the joints' angles on its first step.
/// Throws ecs::Error for a clip play_clip would refuse.
void keyframe_system(ecs::Query<const Person, KeyframePlayer> players, ecs::Query<Joint> joints,
                     ecs::Res<const ecs::Time> time);

/// Moves the root of every person whose clip has root motion (KeyframeClip::root):
/// the clip's frame is laid down so that its key 0 stands where the person stood when
/// the clip began, turned to the person's heading then; through key 0 the root moves
/// from there to the key (only its height changes), then from key to key like the
/// joints (linearly, by each key's easing). A loop goes on from where its last pass
/// ended. Runs after keyframe_system, which advances the players' time. A clip
/// without root motion leaves the root alone.
void root_motion_system(ecs::Query<KeyframePlayer, RootTransform> players);

}  // namespace simhuman::systems
