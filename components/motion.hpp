// Point motion components shared by the demo, the benchmarks and the physics
// systems: a position and a velocity, three floats each.
#pragma once

namespace simhuman {

/// World-space position, metres.
struct Position {
  float x = 0, y = 0, z = 0;
  friend bool operator==(const Position&, const Position&) = default;
};

/// World-space velocity, metres per second.
struct Velocity {
  float x = 0, y = 0, z = 0;
  friend bool operator==(const Velocity&, const Velocity&) = default;
};

}  // namespace simhuman
