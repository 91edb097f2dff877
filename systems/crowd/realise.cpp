// Locomotion for a crowd (see realise.hpp).
#include "systems/crowd/realise.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "components/floor_plan.hpp"
#include "systems/crowd/crowd.hpp"
#include "systems/walk.hpp"

namespace simhuman::crowd {

using systems::GaitSize;
using systems::is_turning;
using systems::pace_at;

namespace {

// The heading the walker will have when the rotation under way is done.
float heading_after_turn(const Walker& wk, const RootTransform& root) {
  if (wk.state == WalkState::rotate_left_leg || wk.state == WalkState::rotate_right_leg)
    return wk.step.heading0 + wk.step.pivot;
  return root.heading;
}

bool side_stepping(const Walker& wk) {
  return wk.state == WalkState::side_left || wk.state == WalkState::side_right ||
         wk.command == WalkCommand::side_left || wk.command == WalkCommand::side_right;
}

void set_pace(Walker& wk, const VelocityWalker& vw, float speed) {
  const Pace p = pace_for(vw, wk.gait->leg_length, speed);
  wk.step_length = p.step_length;
  wk.cadence = p.cadence;
}

// The shortest step the legs make well: 0.2 leg lengths is the keys' limit
// (gait_keys), with a margin.
float shortest_step(const VelocityWalker&, float leg_length) { return std::max(0.25f, 0.22f * leg_length); }

// Where the walker's next step may take it: the step length it would take towards
// heading `h`, shortened so that, from where it will be at its next footfall, the
// step and the half step of stopping after it keep the body clear of the walls;
// 0 when not even the shortest step fits.
struct Room {
  const ObstacleSet* obstacles = nullptr;
  glm::vec2 position{0.0f}, velocity{0.0f};               ///< m, m/s: the body now
  float radius = 0;                                       ///< m
  float people = std::numeric_limits<float>::infinity();  ///< m: RequestedVelocity::room
};

float fitting_step(const Walker& wk, const Room& room, float h, float length, float shortest) {
  // The step under way is the walker's; it ends about where the present motion
  // takes the body in the rest of it.
  const float rest = wk.state == WalkState::stationary ? 0.0f : (1.0f - wk.phase) * wk.step.duration;
  const glm::vec2 footfall = room.position + room.velocity * rest;
  const glm::vec2 dir(std::sin(h), std::cos(h));
  float run = room.people;
  if (room.obstacles != nullptr && !room.obstacles->empty())
    run = std::min(run, clear_run(*room.obstacles, footfall, dir, 1.5f * length, room.radius));
  if (run >= 1.5f * length) return length;
  const float fits = std::floor(run / 1.5f * 100.0f) / 100.0f;  // whole centimetres, as pace_for
  return fits >= shortest ? fits : 0.0f;
}

// The heading of the walker's next step: from `heading` (after the rotation under
// way), the share of `turn` one rotate state takes (equal shares of at most the
// gait's max_pivot, as the walk machine's take_pivot; its thigh limits can make it
// less).
float next_heading(const Walker& wk, float heading, float turn) {
  const float most = wk.gait->max_pivot;
  if (!(most > 0) || turn == 0) return heading;
  return heading + turn / std::max(1.0f, std::ceil(std::abs(turn) / most - 1e-4f));
}

// Walks on (turning by `turn` from `heading` at the footfall) with the pace set, its
// next step, along the heading it will really take, shortened to fit the room at
// the same cadence (slower, as the room allows); stops when not even the shortest
// step fits.
void walk_on(Walker& wk, const Room& room, float heading, float turn, const VelocityWalker& vw) {
  const float fits = fitting_step(wk, room, next_heading(wk, heading, turn), wk.step_length,
                                  shortest_step(vw, wk.gait->leg_length));
  if (fits <= 0) {
    wk.command = WalkCommand::stop;
    wk.turn_request = 0;
    return;
  }
  wk.step_length = std::min(wk.step_length, fits);
  wk.command = WalkCommand::forward;
  wk.turn_request = turn;
}

void realise(Walker& wk, const RootTransform& root, glm::vec2 v, bool brake, const VelocityWalker& vw,
             const Room& room) {
  const float speed = std::hypot(v.x, v.y);
  const float target = speed > 1e-6f ? std::atan2(v.x, v.y) : heading_after_turn(wk, root);
  const float err = wrap_angle(target - heading_after_turn(wk, root));
  if (side_stepping(wk)) {  // a side step finishes first
    wk.command = WalkCommand::stop;
    return;
  }
  if (wk.state == WalkState::stationary) {
    if (speed < vw.start_speed) {
      wk.command = WalkCommand::stop;
      wk.turn_request = 0;
      return;
    }
    set_pace(wk, vw, speed);
    // No room for a step that way (a jam, a wall): stand and wait, rather than
    // turn towards it on the spot (a turn swings the hips round the planted foot,
    // and a jam's turning back and forth walks people into walls).
    if (fitting_step(wk, room, target, wk.step_length, shortest_step(vw, wk.gait->leg_length)) <= 0) {
      wk.command = WalkCommand::stop;
      wk.turn_request = 0;
      return;
    }
    if (std::abs(err) > vw.turn_on_spot) {
      wk.command = WalkCommand::stop;  // turn on the spot first, then set off
      wk.turn_request = err;
      return;
    }
    walk_on(wk, room, heading_after_turn(wk, root), 0, vw);  // small errors are corrected at the first footfalls
    return;
  }
  const bool on_the_spot = wk.step.kind == WalkStep::Kind::pivot;
  if (on_the_spot) {  // turning on the spot: keep turning to the target, then go or stay
    const float turn = std::abs(err) > vw.heading_tolerance ? err : 0.0f;
    if (speed >= vw.start_speed && std::abs(err) <= vw.turn_on_spot) {
      set_pace(wk, vw, speed);
      walk_on(wk, room, heading_after_turn(wk, root), turn, vw);
    } else {
      wk.command = WalkCommand::stop;
      wk.turn_request = turn;
    }
    return;
  }
  if (brake || speed < vw.stop_speed || std::abs(err) > vw.stop_to_turn) {
    wk.command = WalkCommand::stop;
    wk.turn_request = 0;
    return;
  }
  set_pace(wk, vw, speed);
  walk_on(wk, room, heading_after_turn(wk, root), std::abs(err) > vw.heading_tolerance ? err : 0.0f, vw);
}

}  // namespace

Pace pace_for(const VelocityWalker& vw, float leg_length, float speed) {
  const GaitSize pace = pace_at({vw.step0, vw.cadence0}, speed);
  // The legs make 0.2 .. 1.4 leg lengths (gait_keys); keep a margin inside both.
  const float lo = shortest_step(vw, leg_length), hi = std::min(1.25f * vw.step0, 1.3f * leg_length);
  float l = std::clamp(pace.step_length, lo, hi);
  l = std::round(l * 100.0f) / 100.0f;  // 1 cm: the walk keys are cached per length
  const float f = std::clamp(speed / l, 0.6f, 2.6f);
  return {l, f};
}

float clear_run(const ObstacleSet& obstacles, glm::vec2 from, glm::vec2 dir, float length, float radius) {
  thread_local std::vector<std::uint32_t> edges;
  obstacles.edges_near(from + dir * (0.5f * length), 0.5f * length + radius, edges);
  if (edges.empty()) return length;
  auto clearance = [&](glm::vec2 q) {
    float d = std::numeric_limits<float>::max();
    for (const std::uint32_t k : edges) {
      const ObstacleSet::Edge& e = obstacles.edges()[k];
      d = std::min(d, distance_to_segment(e.a, e.b, q));
    }
    return d;
  };
  // Samples 2 cm apart: a body of 0.2 m radius cannot pass a wall between two.
  const float start = clearance(from), allowed = std::min(radius, start);
  const int n = std::max(1, static_cast<int>(std::ceil(length / 0.02f)));
  for (int i = 1; i <= n; ++i) {
    const float t = length * static_cast<float>(i) / static_cast<float>(n);
    if (clearance(from + dir * t) < allowed) return length * static_cast<float>(i - 1) / static_cast<float>(n);
  }
  return length;
}

void realise_velocity_system(ecs::Query<Walker, const RootTransform, const RequestedVelocity, const VelocityWalker,
                                        const CrowdMember, const CrowdMotion>
                                 people,
                             ecs::OptRes<const CrowdScene> scene) {
  const ObstacleSet* obstacles = scene ? &scene->obstacles : nullptr;
  people.par_each(
      [obstacles](Walker& wk, const RootTransform& root, const RequestedVelocity& rv, const VelocityWalker& vw,
                  const CrowdMember& m, const CrowdMotion& mo) {
        if (!wk.gait) return;
        const glm::vec2 v = m.phase == CrowdPhase::moving ? rv.value : glm::vec2(0.0f);
        const Room room{obstacles, mo.position, mo.velocity, m.radius + 0.02f, rv.room};
        realise(wk, root, v, rv.brake && m.phase == CrowdPhase::moving, vw, room);
      },
      128);
}

void point_mover_system(ecs::Query<RootTransform, PointMover, const RequestedVelocity> people,
                        ecs::Res<const ecs::Time> time) {
  const float dt = static_cast<float>(time->dt);
  people.par_each(
      [dt](RootTransform& root, PointMover& pm, const RequestedVelocity& rv) {
        glm::vec2 dv = rv.value - pm.velocity;
        const float most = pm.max_acceleration * dt, len = std::hypot(dv.x, dv.y);
        if (len > most) dv *= most / len;
        pm.velocity += dv;
        root.translation.x += pm.velocity.x * dt;
        root.translation.z += pm.velocity.y * dt;
        if (std::hypot(pm.velocity.x, pm.velocity.y) > 0.05f) root.heading = std::atan2(pm.velocity.x, pm.velocity.y);
      },
      1024);
}

void crowd_sense_system(ecs::Query<CrowdMotion, const RootTransform, ecs::Opt<const PointMover>> people,
                        ecs::Res<const ecs::Time> time) {
  const float dt = static_cast<float>(time->dt);
  if (dt <= 0) return;
  // A walker's root moves in surges within a step (about 0.5 s); smoothing over an
  // eighth of a second keeps the avoidance from reading those surges as intent
  // while following a change of pace within a step.
  const float alpha = std::min(1.0f, dt / 0.125f);
  people.par_each(
      [dt, alpha](CrowdMotion& m, const RootTransform& root, const PointMover* pm) {
        const glm::vec2 p(root.translation.x, root.translation.z);
        if (pm) {
          m.velocity = pm->velocity;
        } else {
          const glm::vec2 measured = (p - m.position) / dt;
          m.velocity += alpha * (measured - m.velocity);
        }
        m.previous = m.position;
        m.position = p;
      },
      1024);
}

}  // namespace simhuman::crowd
