// The steering system (see steering.hpp).
#include "systems/steering.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "systems/walk.hpp"

namespace simhuman::systems {

namespace {
// One person: true when it has arrived (standing, facing as asked).
bool steer(Walker& wk, const RootTransform& root, Destination& d, const SteeringTuning& t) {
  if (d.step_length <= 0) d.step_length = wk.step_length;
  const glm::vec2 to(d.point.x - root.translation.x, d.point.z - root.translation.z);
  const float dist = std::hypot(to.x, to.y);
  const float err = dist > 1e-6f ? wrap_angle(std::atan2(to.x, to.y) - root.heading) : 0.0f;
  if (wk.state == WalkState::side_left || wk.state == WalkState::side_right || wk.command == WalkCommand::side_left ||
      wk.command == WalkCommand::side_right || wk.command == WalkCommand::backward) {
    wk.command = WalkCommand::stop;  // finish what it was doing first
    return false;
  }
  if (wk.state != WalkState::stationary) {
    if (dist <= d.radius + stopping_distance(wk) || std::abs(err) > t.off_course) {
      wk.command = WalkCommand::stop;
      return false;
    }
    if (std::abs(err) > t.turn_threshold && !is_turning(wk)) wk.turn_request += err;
    return false;
  }
  if (dist > std::max(d.radius, 0.2f)) {
    // Set off with steps no longer than the way is (starting and stopping cover one step).
    wk.step_length = std::clamp(dist - 0.5f * d.radius, t.min_step, d.step_length);
    if (std::abs(err) > t.turn_threshold) {
      wk.command = WalkCommand::stop;
      if (!is_turning(wk)) wk.turn_request += err;
    } else {
      wk.command = WalkCommand::forward;
    }
    return false;
  }
  wk.command = WalkCommand::stop;
  if (is_turning(wk)) return false;
  if (d.heading) {
    const float herr = wrap_angle(*d.heading - root.heading);
    if (std::abs(herr) > d.heading_tolerance) {
      wk.turn_request += herr;
      return false;
    }
  }
  wk.step_length = d.step_length;
  return true;
}
}  // namespace

void steering_system(ecs::Query<Walker, const RootTransform, Destination> people,
                     ecs::OptRes<const SteeringTuning> tuning, ecs::Res<const ecs::Time> time,
                     ecs::EventWriter<GoalReached> reached, ecs::Commands cmd) {
  const SteeringTuning t = tuning ? *tuning : SteeringTuning{};
  people.par_each(
      [&](Walker& wk, const RootTransform& root, Destination& d) {
        if (!d.arrived && steer(wk, root, d, t)) d.arrived = true;
      },
      64);
  const double now = time->sim_time;
  people.each([&](ecs::Entity e, Walker&, const RootTransform&, Destination& d) {
    if (!d.arrived) return;
    reached.send(GoalReached{e, glm::vec3(d.point.x, 0.0f, d.point.z), now});
    cmd->remove<Destination>(e);
  });
}

}  // namespace simhuman::systems
