// Point integration: the explicit Euler position update p += v * dt over every
// entity with a Position and a Velocity. The physics issue's integrator (forces,
// time of impact) builds on the same components.
#pragma once
#include "components/motion.hpp"
#include "ecs/resources.hpp"
#include "ecs/system.hpp"

namespace simhuman::systems {

/// p += v * dt for one step of `dt` seconds.
void integrate_positions(ecs::Query<Position, const Velocity> q, float dt);

/// The scheduler form: reads Time::dt (seconds) of the stage it runs in.
void integrate_positions_system(ecs::Query<Position, const Velocity> q, ecs::Res<const ecs::Time> time);

}  // namespace simhuman::systems
