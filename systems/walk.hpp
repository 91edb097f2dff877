// The walk state machine (dissertation, Design §4.4, Figs. 4.7 and 4.8): walking
// forwards and backwards, side steps and turning on the spot or while walking, by
// keyframe interpolation between the walk keys, with the body moved by its planted
// foot.
//
// How a step is made:
// * Every step interpolates the joints from the pose the step began in to its
//   target key (walk1 / walk2, side1 / side2, rest; the side step's second half
//   passes through side2) with the dissertation's R + t·D on each angle (Euler-
//   linear, as Interpolation::euler_linear, which keeps every angle inside the
//   joint limits since both ends are). The planted leg and the arms move linearly
//   in time while walking (eased in when starting, out when stopping, in and out
//   for side steps and turns on the spot); the swinging leg follows a Hermite
//   curve whose end slopes make the foot leave and reach the floor with no speed
//   over the ground (its overshoot stops at the limits), and its knee is lifted at
//   mid-swing so the foot clears the floor. Joints a key does not set keep the
//   rest pose's angles (the rest key's own unset joints: zero).
// * Root motion: after computing a tick's angles (as the joints will hold them:
//   clamped to the limits, joints fixed by the level of detail or, with
//   drive_arms off, the arms and torso left as they are), the walker computes
//   (forward kinematics of root joint -> thigh -> shin -> foot) the sole points of
//   the planted foot in the old and the new pose and moves RootTransform so the lowest
//   of them (the contact: the heel after heel strike, the toe at push-off) stays
//   where it was on the floor; the height puts that contact on y = 0 (and no foot
//   below it). So the body is carried forwards by rolling over the planted foot,
//   and the speed is whatever the poses give: gait_keys scales the leg swing of
//   walk1 / walk2 until one step carries the body exactly step_length.
// * Turning (Fig. 4.7) starts only with a foot planted: at once when stationary,
//   otherwise at the next footfall. During a rotate state the heading changes by
//   up to GaitAsset::max_pivot (the thighs' axial range, 45° on the shipped bodies)
//   while the planted thigh counter-rotates by the same angle about the vertical,
//   so the planted foot stays exactly where and how it was on the floor: the body
//   turns about it. The leg swinging meanwhile lands in the new direction; the
//   planted leg untwists during its next swing. Bigger requests take more rotate
//   states (90° takes two, one per leg — the dissertation's two states), equal
//   shares each. On the spot the swinging foot is lifted and set down alongside,
//   and after the last rotation a stopping step brings the other foot alongside.
// * Commands are read at footfalls (stop, a new direction) or when stationary, as
//   are step_length (new GaitKeys) and cadence. A tick that crosses a footfall is
//   split there, so the planted foot switches exactly at the footfall.
// * Foot skate is measured apart from all this, by foot_skate_system, from the
//   skeleton's JointTransforms (FootSkate). On the shipped man and woman it stays
//   under 5.5 mm per step walking forwards, backwards, sideways and turning (the
//   contact points of a rigid foot rolling over its sole move a few millimetres
//   while they are near the floor); `simhuman gait` prints it per mode.
//
// Scheduling: walk_system runs in FixedUpdate in sets::locomotion, before the
// skeleton (which turns the angles into JointTransforms); foot_skate_system in
// sets::measure, after it. add_walking (and LocomotionPlugin) register both.
//
//   auto gait = systems::make_gait(body, rest, walk1, walk2, side1, side2);
//   // or, from the .pos files: systems::make_gait(body, io::read_gait_postures(body, dir))
//   systems::attach_walker(w, person, gait, 1.75f);
//   systems::walk(w, person, WalkCommand::forward);
//   systems::turn_by(w, person, glm::radians(90.0f));
#pragma once
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "components/body_model.hpp"
#include "components/events.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/posture.hpp"
#include "components/transform.hpp"
#include "components/walk.hpp"
#include "ecs/resources.hpp"
#include "ecs/scheduler.hpp"
#include "ecs/system.hpp"
#include "ecs/world.hpp"
#include "systems/sets.hpp"

namespace simhuman::systems {

/// The GaitAsset of a body from its rest, walk and side-step postures. Finds the
/// leg joints by name (Hip, Left_/Right_Thigh, _Shin, _Foot), the sole contact
/// points from the foot meshes, and levels side1. Throws std::invalid_argument
/// naming what is missing (a joint, a foot mesh) or a posture naming a joint the
/// body lacks.
std::shared_ptr<const GaitAsset> make_gait(const BodyModel& body, const Posture& rest, const Posture& walk1,
                                           const Posture& walk2, const Posture& side1, const Posture& side2);
/// make_gait over the five postures of `p`.
std::shared_ptr<const GaitAsset> make_gait(const BodyModel& body, const GaitPostures& p);

/// The walk keys for a step length (m): walk1 / walk2 with the leg swing scaled so
/// one step moves the body step_length (within 1 mm), levelled so front heel and
/// back toe touch the floor together. Throws std::invalid_argument for a step
/// length the body cannot make (not finite, or outside 0.2 .. 1.4 leg lengths).
std::shared_ptr<const GaitKeys> gait_keys(const GaitAsset& gait, float step_length);
/// gait_keys through the gait's cache (GaitAsset::key_cache): equal step lengths
/// share one GaitKeys. The walk system uses it at every change of step length;
/// callers that vary the length continuously should round it (a crowd: to 1 cm)
/// so the cache stays small (it stops caching beyond 4,096 lengths per gait).
std::shared_ptr<const GaitKeys> cached_gait_keys(const GaitAsset& gait, float step_length);

/// How far (m, horizontally, model frame) the body moves while the `planted` foot
/// rolls from pose `from` to pose `to` (the walk system's root motion, replayed):
/// for one walk cycle step, the step length.
glm::vec3 step_displacement(const GaitAsset& gait, const std::vector<glm::vec3>& from, const std::vector<glm::vec3>& to,
                            Foot planted);

/// Step length and cadence for a stature (m), from docs/anthropometry.md §5.
struct GaitSize {
  float step_length = 0;  ///< m
  float cadence = 0;      ///< steps per second
};
GaitSize gait_size(float stature);
/// The step length and cadence for walking at `speed` (m/s) with a natural gait:
/// people walk faster with both longer and quicker steps, so each is scaled by the
/// square root of the speed ratio, keeping their ratio to the natural gait's.
GaitSize pace_at(GaitSize natural, float speed);

/// Gives a person a Walker (and a FootSkate) for the body's gait, sized for its
/// stature (gait_size). Replaces an existing Walker. Throws std::invalid_argument
/// for a stature outside 1.0 .. 2.5 m or a gait of another body (joint count), and
/// ecs::Error if the entity is not a person.
void attach_walker(ecs::World& w, ecs::Entity person, std::shared_ptr<const GaitAsset> gait, float stature);

/// How far (m) the body still moves forwards if told to stop now: the rest of the
/// step under way and the half step of stopping (nothing from a turn on the spot).
float stopping_distance(const Walker& wk);
/// True while the walker turns: a turn still requested, or a rotate state under way.
inline bool is_turning(const Walker& wk) {
  return std::abs(wk.turn_request) > kTurnEpsilon || wk.state == WalkState::rotate_left_leg ||
         wk.state == WalkState::rotate_right_leg;
}
/// Sets the walker's command (taken up at the next footfall, or at once when stationary).
void walk(ecs::World& w, ecs::Entity person, WalkCommand command);
/// Adds `radians` to the walker's turn request (+ = to the left).
/// Throws std::invalid_argument for a non-finite angle.
void turn_by(ecs::World& w, ecs::Entity person, float radians);
/// The walker's state. These three throw std::invalid_argument for an entity that
/// is not alive or has no Walker.
WalkState walk_state(const ecs::World& w, ecs::Entity person);

/// "stationary", "starting", ... (the enumerator's name).
const char* walk_state_name(WalkState s);

/// One fixed step: advances every walker by Time::dt, writes its joints (set_angles)
/// and moves its RootTransform. Walkers are processed in parallel when the query
/// has a thread pool; then each footfall is sent as a Footfall event (in query
/// order). FixedUpdate, sets::locomotion.
void walk_system(ecs::Query<Walker, RootTransform, const Person> walkers, ecs::Query<Joint> joints,
                 ecs::Res<const ecs::Time> time, ecs::EventWriter<Footfall> footfalls);

/// Measures foot skate (FootSkate) from the JointTransforms. FixedUpdate, after the skeleton system.
void foot_skate_system(ecs::Query<const Walker, FootSkate, const Person> walkers,
                       ecs::Query<const JointTransform> transforms);

/// Registers "walk" (sets::locomotion) and "walk.foot_skate" (sets::measure) in
/// FixedUpdate and the Footfall event (LocomotionPlugin does this).
void add_walking(ecs::Scheduler& s, ecs::World& w);

/// Runs walk_system, update_skeletons and foot_skate_system once with dt (tests,
/// tools). Creates the Time resource if missing and sets its dt.
void step_walking(ecs::World& w, double dt);

/// The sole points (GaitLeg::sole) of one foot in world space, from its JointTransform.
std::vector<glm::vec3> sole_world(const ecs::World& w, ecs::Entity person, Foot foot);

}  // namespace simhuman::systems
