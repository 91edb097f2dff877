// The steering system: walks every person that has a Destination there through the
// walk machine's own inputs (command, turn request, step length), the way a person
// does: turn on the spot towards a point that is well off to the side, walk, correct
// the heading at footfalls, shorten the last steps and stop so the stopping step
// ends about at the point, then turn to the heading asked for.
//
// Scheduled by SteeringPlugin in sets::decide. Each person is independent (it
// writes only its own Walker), so people are steered in parallel; arrivals are
// sent as GoalReached events after the parallel part, in query order.
#pragma once
#include "components/events.hpp"
#include "components/person.hpp"
#include "components/steering.hpp"
#include "components/walk.hpp"
#include "ecs/resources.hpp"
#include "ecs/system.hpp"

namespace simhuman::systems {

/// Tuning of the steering, with the reasons for each figure.
struct SteeringTuning {
  /// Heading error (radians) above which a stationary person turns on the spot
  /// before setting off, and a walking one asks for a turn at the next footfall.
  float turn_threshold = 0.3f;
  /// Heading error (radians) at which a walking person gives up and stops to turn
  /// on the spot instead (walking on would circle the point).
  float off_course = 1.2f;
  /// The shortest step the walker makes when setting off close to the point, m.
  float min_step = 0.25f;
};

/// One fixed step of steering. `tuning` is optional (defaults above).
void steering_system(ecs::Query<Walker, const RootTransform, Destination> people,
                     ecs::OptRes<const SteeringTuning> tuning, ecs::Res<const ecs::Time> time,
                     ecs::EventWriter<GoalReached> reached, ecs::Commands cmd);

}  // namespace simhuman::systems
