// Steering a walker to a point: the Destination a person walks to (the steering
// plugin's input; the facade's go_to sets it). The walk machine decides the feet.
#pragma once
#include <optional>

#include <glm/vec3.hpp>

namespace simhuman {

/// On a person with a Walker: walk to `point` and stop there, then (optionally)
/// turn to `heading`. Removed, and GoalReached sent, on arrival.
struct Destination {
  glm::vec3 point{0.0f};            ///< on the floor, world, m (y is ignored)
  float radius = 0.25f;             ///< arrived when the root is this close, m (a step is 0.25 m at least)
  std::optional<float> heading;     ///< radians about +Y (0 = +Z) to face on arrival; none: as it comes
  float heading_tolerance = 0.05f;  ///< radians
  /// The walker's own step length, m, kept while the last steps are shortened and
  /// given back on arrival (0: read from the Walker when steering starts).
  float step_length = 0;
  bool arrived = false;  ///< set by the steering system; the Destination goes at the end of that step
};

}  // namespace simhuman
