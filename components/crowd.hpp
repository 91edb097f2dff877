// A person in a crowd: what the crowd systems (systems/crowd/) keep per person,
// split by who writes it so the systems run in parallel without sharing:
//
//   navigation  reads CrowdMotion, writes NavPath and PreferredVelocity
//   avoidance   reads CrowdMotion and PreferredVelocity (a snapshot), writes RequestedVelocity
//   locomotion  reads RequestedVelocity: the walk machine realises it with the feet
//               (systems/crowd/realise.hpp), or a PointMover moves the root directly
//   sensing     reads RootTransform and the Walker, writes CrowdMotion
//
// The crowd requests a velocity; the feet decide where the body goes, and the
// next tick's avoidance sees where it went. Every field is per person and plain.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace simhuman {

/// Where a crowd member is in its evacuation or trip.
enum class CrowdPhase : std::uint8_t {
  waiting,  ///< before its pre-movement time is over: stands where it is
  moving,   ///< on its way
  arrived,  ///< reached a goal that says stay: stands there
  left,     ///< crossed an exit (the entity is removed at the end of that tick)
};

/// One person of a crowd (spawned by systems::crowd::spawn_crowd).
struct CrowdMember {
  /// Stable number of this person in the scene (spawn order), the same on every
  /// run and every thread count: ties between people are broken by it.
  std::uint32_t id = 0;
  std::uint16_t region = 0;  ///< the FloorPlan region it was spawned in
  /// The FloorPlan goal it follows; kNoGoal: the nearest open exit.
  std::uint16_t goal = kNoGoal;
  std::uint16_t waypoint = 0;  ///< the goal's next waypoint (== size: on to the exit)
  CrowdPhase phase = CrowdPhase::waiting;
  float radius = 0.2f;       ///< m, the body's radius in the floor plane (overlaps are measured with it)
  float free_speed = 1.34f;  ///< m/s, its preferred speed on a free way (docs/crowds.md)
  double start_time = 0;     ///< s, when it sets off (after its pre-movement time)
  double end_time = -1;      ///< s, when it arrived or left (−1: not yet)
  glm::vec2 start{0.0f};     ///< where it started, floor m (for travel distance)
  static constexpr std::uint16_t kNoGoal = std::numeric_limits<std::uint16_t>::max();
};

/// Where a crowd member is and how it moves, in the floor plane (x, z): m and m/s.
/// Written once per tick from the body (or by the PointMover); read by everyone else.
struct CrowdMotion {
  glm::vec2 position{0.0f};
  glm::vec2 velocity{0.0f};
  glm::vec2 previous{0.0f};  ///< the position one tick before (for counting lines crossed)
};

/// The velocity navigation asks for (towards the next corner of the path, at the
/// free speed), m/s in the floor plane.
struct PreferredVelocity {
  glm::vec2 value{0.0f};
};

/// The velocity the avoidance chose, m/s in the floor plane: what the locomotion is
/// asked to realise.
struct RequestedVelocity {
  glm::vec2 value{0.0f};
  /// Stop at the next footfall: keeping the present motion until a walker can
  /// change it (its next footfall, then half a step to stand) would take it into a
  /// wall or into someone (systems/crowd/crowd.hpp, crowd.avoid).
  bool brake = false;
  /// m: how far a walker can go along `value` from its next footfall before its
  /// body meets someone where they will be by then (crowd.avoid); its next step and
  /// the half step of stopping after it must fit. Infinity: nobody in the way.
  float room = std::numeric_limits<float>::infinity();
  /// m: how far a walker can go along its present motion from where it is now
  /// before its body meets another where that one is now (crowd.avoid; infinity:
  /// nobody in the way, or standing). When the rest of the step under way and the
  /// half step of stopping would not fit, the walker halts within its step.
  float ahead = std::numeric_limits<float>::infinity();
  /// The nearest others within a metre now (crowd.avoid), nearest first: floor x,
  /// z (m) and body radius (m) in each, `nearby_count` of them. A walker's moves on
  /// the spot (a turn about a foot, a side step) must not bring its body into theirs
  /// (nor nearer, when it is already too near).
  static constexpr std::size_t kNearby = 4;
  std::array<glm::vec3, kNearby> nearby{};
  std::uint8_t nearby_count = 0;
  /// m/s: the PreferredVelocity this was chosen for. A walker the avoidance holds
  /// below its start speed for a while steps the preferred way when a step fits
  /// (VelocityWalker::patience); `room` is then measured along it.
  glm::vec2 preferred{0.0f};
};

/// The way a crowd member follows: the string-pulled corners of its navigation
/// path (floor m), the next one to head for, and the navigation mesh version it
/// was planned on (a door closed or the fire spread: plan again).
struct NavPath {
  std::vector<glm::vec2> corners;
  std::uint32_t next = 0;
  std::uint32_t mesh_version = 0;
  glm::vec2 target{0.0f};  ///< where the path ends (the goal's waypoint or the exit's point)
  bool valid = false;      ///< false: (re)plan before following
  bool reaches = false;    ///< the path ends at the target (not only as near as the mesh allows)
  float replan_in = 0;     ///< s until the next periodic check of the path
};

/// Sent when a crowd member crosses an exit (it is removed at the end of the tick).
struct PersonLeft {
  std::uint32_t id = 0;    ///< CrowdMember::id
  std::uint16_t exit = 0;  ///< the FloorPlan exit
  double time = 0;         ///< s
  double travel_time = 0;  ///< s, from setting off (after the pre-movement time)
};
/// Sent when a crowd member reaches the last waypoint of a goal that says stay.
struct PersonArrived {
  std::uint32_t id = 0;
  std::uint16_t goal = 0;
  double time = 0;
  double travel_time = 0;
};

/// A crowd member moved as a point (the behaviour level of detail, and tests of the
/// crowd alone): its root follows RequestedVelocity directly, with this acceleration
/// limit, instead of through a Walker.
struct PointMover {
  /// m/s². The avoidance assumes its velocities are taken up at once, so a slower
  /// mover lags it into contacts (the evacuation test overlapped 4 cm at 2 m/s²);
  /// at 4 m/s² and more the circle of 100 jammed for some. The crowd's outcomes are
  /// this sensitive (docs/crowds.md §8): 3 passes every shipped scene's test.
  float max_acceleration = 3.0f;
  glm::vec2 velocity{0.0f};  ///< m/s, the velocity it moves with now
};

}  // namespace simhuman
