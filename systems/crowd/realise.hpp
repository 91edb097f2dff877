// Locomotion for a crowd: the walk machine realises the velocity the crowd asks
// for (RequestedVelocity) with the feet, the way a person does — speed through
// step length and cadence, heading through the turn states at footfalls (turning
// on the planted foot), stopping and starting, turning on the spot and side steps
// when it is crowded — so the feet stay planted and the body goes where they take
// it. A PointMover moves a person's root straight along the request instead (the
// behaviour level of detail, and crowd tests without bodies). crowd_sense_system
// then reads where everyone went into CrowdMotion for the next tick's avoidance.
//
// Speed. Asked for speed v, a person walks at systems::pace_at its natural gait
// (l0 at f0, systems::gait_size): l = l0·√(v/v0) and f = f0·√(v/v0) with
// v0 = l0·f0, so slower walking is both shorter and slower steps. Lengths are
// rounded to 1 cm (the walk keys are cached per length) and kept within what the
// legs can make; the cadence then gives the speed.
#pragma once
#include "components/crowd.hpp"
#include "components/person.hpp"
#include "components/walk.hpp"
#include "ecs/resources.hpp"
#include "ecs/system.hpp"
#include "systems/crowd/spatial_grid.hpp"

namespace simhuman::crowd {

struct CrowdScene;

/// m/s: the slowest request that sets a standing walker off (VelocityWalker's
/// default start_speed; its shortest steps at its slowest cadence are about this).
inline constexpr float kWalkerStartSpeed = 0.20f;

/// On a crowd member with a Walker: its natural pace and how it follows requests.
struct VelocityWalker {
  float step0 = 0.7f;                     ///< natural step length, m (gait_size for its stature)
  float cadence0 = 1.9f;                  ///< natural cadence, steps/s
  float stop_speed = 0.10f;               ///< a request slower than this (m/s) stops a walking person
  float start_speed = kWalkerStartSpeed;  ///< and one at least this fast sets a standing person off
  float turn_on_spot = 0.6f;              ///< radians: a standing person further off than this turns before setting off
  float stop_to_turn = 2.0f;              ///< radians: a walking person this far off course stops and turns on the spot
  float heading_tolerance = 0.04f;        ///< radians: smaller heading errors are left alone
  /// s: a walker the avoidance holds below start_speed this long while its
  /// preferred velocity is faster steps the preferred way, slowly (held_speed),
  /// wherever a step fits: a person in a jam steps into a gap that opens rather
  /// than waiting for the avoidance's faint nudges, which feet cannot realise.
  float patience = 1.0f;
  float held_speed = 0.5f;  ///< m/s, the pace of those steps
  float held = 0;           ///< s held back so far (kept by realise_velocity_system)
};

/// The step length (m) and cadence (steps/s) a walker with this natural pace uses
/// for speed v (m/s), within the gait's limits (leg_length: GaitAsset::leg_length).
struct Pace {
  float step_length = 0, cadence = 0;
};
Pace pace_for(const VelocityWalker& vw, float leg_length, float speed);

/// Sets every crowd walker's command, turn request, step length and cadence from
/// its RequestedVelocity (parallel over people). FixedUpdate, sets::Steer, after the
/// avoidance and before the walk system. With a CrowdScene, a walker's next step
/// also fits the floor: where it will be at its next footfall, the step it is about
/// to take plus the half step it would need to stop after it must keep its body
/// clear of every wall; the step is shortened to fit, or the walker stops (a walker
/// cannot change a step once it has begun, so this is the last moment to decide).
void realise_velocity_system(ecs::Query<Walker, const RootTransform, const RequestedVelocity, VelocityWalker,
                                        const CrowdMember, const CrowdMotion>
                                 people,
                             ecs::OptRes<const CrowdScene> scene, ecs::Res<const ecs::Time> time);

/// How far (m, at most `length`) a disc of `radius` can move from `from` along the
/// unit `dir` before it comes nearer than its radius to a wall edge (or, starting
/// nearer, nearer than it started).
float clear_run(const ObstacleSet& obstacles, glm::vec2 from, glm::vec2 dir, float length, float radius);

/// Moves PointMover people along their request (acceleration-limited), facing
/// where they go. FixedUpdate, sets::Locomotion.
void point_mover_system(ecs::Query<RootTransform, PointMover, const RequestedVelocity> people,
                        ecs::Res<const ecs::Time> time);

/// CrowdMotion from the bodies: the root's floor position, and its velocity over
/// the last tick smoothed over an eighth of a second (a walker's root speeds up
/// and slows down within each step). FixedUpdate, sets::Measure.
void crowd_sense_system(ecs::Query<CrowdMotion, const RootTransform, ecs::Opt<const PointMover>> people,
                        ecs::Res<const ecs::Time> time);

}  // namespace simhuman::crowd
