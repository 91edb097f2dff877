// The framework's event types (ecs/event.hpp): what happened this frame, sent by the
// systems that saw it happen and read by counters, tools and user code.
//
//   in a system:  void count(ecs::EventReader<BallCaught> caught, ...) { caught.each(...); }
//   outside:      ecs::EventCursor<BallCaught> cur; cur.each(world.resource<ecs::Events<BallCaught>>(), ...);
//
// Times are simulated seconds (Time::sim_time when sent); positions world, metres.
#pragma once
#include <cstdint>

#include <glm/vec3.hpp>

#include "components/walk.hpp"
#include "ecs/entity.hpp"

namespace simhuman {

/// A ball left a hand in a throw (agents plugin).
struct BallThrown {
  ecs::Entity ball, thrower, receiver;  ///< receiver: whom it was thrown to
  glm::vec3 aim{0.0f};                  ///< where it was aimed, m
  double time = 0;
};
/// A thrown ball was caught before it touched the floor or a wall (agents plugin).
struct BallCaught {
  ecs::Entity ball, catcher, thrower;
  float aim_error = 0;  ///< distance of the catch point from the thrower's aim point, m
  double time = 0;
};
/// A thrown ball reached the floor or a wall before anyone caught it (agents plugin).
struct BallDropped {
  ecs::Entity ball, thrower, receiver;
  double time = 0;
};
/// A free ball (not thrown to the one who took it) was grasped (agents plugin).
struct BallPickedUp {
  ecs::Entity ball, by;
  double time = 0;
};
/// Someone started a kick at a ball (agents plugin).
struct BallKicked {
  ecs::Entity ball, by;
  double time = 0;
};
/// A foot came down at the end of a step (locomotion plugin).
struct Footfall {
  ecs::Entity person;
  Foot foot = Foot::left;    ///< the new stance foot; none when the step ended standing (both feet down)
  glm::vec3 position{0.0f};  ///< the person's root on the floor then, m
  double time = 0;
};
/// A ball hit something (physics plugin).
struct Contact {
  enum class With : std::uint8_t { plane, limb, ball };
  ecs::Entity ball;
  ecs::Entity other;  ///< the plane's, joint's or other ball's entity
  With with = With::plane;
  glm::vec3 point{0.0f};   ///< the ball's centre at contact, m
  float normal_speed = 0;  ///< closing speed along the normal before the response, m/s
  double time = 0;
};
/// A person reached the point it was sent to (Destination; steering plugin).
struct GoalReached {
  ecs::Entity person;
  glm::vec3 goal{0.0f};  ///< m
  double time = 0;
};

}  // namespace simhuman
