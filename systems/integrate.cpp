// Point integration (see integrate.hpp).
#include "systems/integrate.hpp"

namespace simhuman::systems {

void integrate_positions(ecs::Query<Position, const Velocity> q, float dt) {
  q.par_each(
      [dt](Position& p, const Velocity& v) {
        p.x += v.x * dt;
        p.y += v.y * dt;
        p.z += v.z * dt;
      },
      16384);
}

void integrate_positions_system(ecs::Query<Position, const Velocity> q, ecs::Res<const ecs::Time> time) {
  integrate_positions(q, static_cast<float>(time->dt));
}

}  // namespace simhuman::systems
