// The framework's system sets: the phases of one fixed step, in order. Plugins put
// their systems in these sets, and a user's system is ordered against the sets
// (`.in_set(sets::decide)`, `.after(sets::locomotion).before(sets::posing)`), never
// against another module's system names.
//
//   decide      choose what to do, in two parts:
//     plan        decide what to do and where to go: the ball game's agents
//     steer       turn where to go into walker commands: steering to a Destination
//   locomotion  the walk machine moves the legs and the root
//   posing      keyframe clips, reach IK, look-at: the rest of the joints
//   skeleton    joint angles -> joint matrices
//   measure     read-only diagnostics of the pose (foot skate, joint limits)
//   interact    hands and balls (catching)
//   physics     balls: limbs tracked, grasped balls carried, free balls stepped
//   record      counters and logs from the step's events
//
// Set names are capitalised; system names are lower case with dots
// ("physics.step"), so a name says which it is. configure_pipeline declares the
// order; every plugin calls it, so any one plugin alone still gets it.
#pragma once
#include "ecs/scheduler.hpp"

namespace simhuman::systems {

namespace sets {
inline constexpr const char* decide = "Decide";
inline constexpr const char* plan = "Plan";    ///< in Decide
inline constexpr const char* steer = "Steer";  ///< in Decide, after Plan
inline constexpr const char* locomotion = "Locomotion";
inline constexpr const char* posing = "Posing";
inline constexpr const char* skeleton = "Skeleton";
inline constexpr const char* measure = "Measure";
inline constexpr const char* interact = "Interact";
inline constexpr const char* physics = "Physics";
inline constexpr const char* record = "Record";
}  // namespace sets

/// Declares the sets above and their order in FixedUpdate (idempotent).
inline void configure_pipeline(ecs::Scheduler& s) {
  if (s.has_set(sets::record)) return;
  s.configure_set(sets::plan).in_set(sets::decide);
  s.configure_set(sets::steer).in_set(sets::decide).after(sets::plan);
  s.configure_set(sets::locomotion).after(sets::decide);
  s.configure_set(sets::posing).after(sets::locomotion);
  s.configure_set(sets::skeleton).after(sets::posing);
  s.configure_set(sets::measure).after(sets::skeleton);
  s.configure_set(sets::interact).after(sets::skeleton);
  s.configure_set(sets::physics).after(sets::interact);
  s.configure_set(sets::record).after(sets::physics).after(sets::measure);
}

}  // namespace simhuman::systems
