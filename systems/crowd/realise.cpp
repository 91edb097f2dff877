// Locomotion for a crowd (see realise.hpp).
#include "systems/crowd/realise.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "components/floor_plan.hpp"
#include "systems/crowd/crowd.hpp"
#include "systems/walk.hpp"

namespace simhuman::crowd {

using systems::GaitSize;
using systems::is_turning;
using systems::pace_at;

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// How far q is from the nearest of the given obstacle edges (m; the float maximum
// when there are none).
float wall_clearance(const ObstacleSet& obstacles, const std::vector<std::uint32_t>& edges, glm::vec2 q) {
  float d = std::numeric_limits<float>::max();
  for (const std::uint32_t k : edges) {
    const ObstacleSet::Edge& e = obstacles.edges()[k];
    d = std::min(d, distance_to_segment(e.a, e.b, q));
  }
  return d;
}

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
  const RequestedVelocity* request = nullptr;             ///< its nearby others
};

// Whether the body at q is clear of the nearby others: no nearer to one than the
// two radii (room.radius has the margin), or than it is now when nearer already.
bool clear_of_people(const Room& room, glm::vec2 q) {
  if (room.request == nullptr) return true;
  for (std::size_t k = 0; k < room.request->nearby_count; ++k) {
    const glm::vec3 o = room.request->nearby[k];
    const glm::vec2 p(o.x, o.y);
    const float rr = room.radius + o.z, now = glm::distance(room.position, p);
    if (glm::distance(q, p) < std::min(rr, now)) return false;
  }
  return true;
}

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

// Where a turn on the spot by `turn` from `heading` takes the body: the walk
// machine turns it about the planted foot (the left one for a left turn), so the
// root swings on a circle round that foot, by about 2·w·sin(turn/2) for a foot w to
// the side. Returns the turn to take: `turn`, or less (down to none) while the
// swing would take the body nearer a wall than its radius (or than it is already).
float turn_that_fits(const Walker& wk, const Room& room, float heading, float turn) {
  if (turn == 0) return turn;
  // The foot it turns about: from standing, the left one for a left turn; a turn
  // already on the spot goes on about the foot that lands now.
  const bool left_foot = wk.step.kind == WalkStep::Kind::pivot ? wk.planted == Foot::right : turn > 0;
  const GaitLeg& leg = wk.gait->legs[left_foot ? 0 : 1];
  // Only the next rotate state's share is taken before this is asked again.
  const float share = next_heading(wk, 0.0f, turn);
  const float side = 0.5f * (leg.heel.x + leg.ball.x);  // model +X is the body's left
  // The planted foot on the floor; model +X is world (cos h, −sin h).
  const glm::vec2 foot = room.position + side * glm::vec2(std::cos(heading), -std::sin(heading));
  const glm::vec2 arm = room.position - foot;
  thread_local std::vector<std::uint32_t> edges;
  edges.clear();
  if (room.obstacles != nullptr && !room.obstacles->empty())
    room.obstacles->edges_near(room.position, room.radius + std::abs(side) + 0.05f, edges);
  auto clearance = [&](glm::vec2 q) {
    return edges.empty() ? std::numeric_limits<float>::max() : wall_clearance(*room.obstacles, edges, q);
  };
  const float allowed = std::min(room.radius, clearance(room.position));
  for (float t = share; t == share || std::abs(t) > 0.05f; t *= 0.5f) {
    bool ok = true;
    for (int i = 1; i <= 4 && ok; ++i) {
      const float a = t * static_cast<float>(i) / 4.0f, c = std::cos(a), s = std::sin(a);
      // rotate_y by a, in floor (x, z) coordinates
      const glm::vec2 q = foot + glm::vec2(c * arm.x + s * arm.y, -s * arm.x + c * arm.y);
      ok = (edges.empty() || clearance(q) >= allowed) && clear_of_people(room, q);
    }
    if (ok) return t == share ? turn : t;
  }
  return 0.0f;
}

// Whether a side step towards the body's left (err > 0) or right fits: the body
// moves GaitAsset::side_step that way, which must keep it clear of the walls and
// within the room to others (measured along the request, which points about that
// way).
bool side_step_fits(const Walker& wk, const Room& room, const RootTransform& root, float err) {
  const float step = wk.gait->side_step;
  if (!(step > 0.05f)) return false;
  const float h = root.heading + (err > 0 ? 0.5f : -0.5f) * kPi;
  const glm::vec2 dir(std::sin(h), std::cos(h));
  for (int i = 1; i <= 4; ++i)
    if (!clear_of_people(room, room.position + dir * (step * static_cast<float>(i) / 4.0f))) return false;
  if (room.obstacles == nullptr || room.obstacles->empty()) return true;
  return clear_run(*room.obstacles, room.position, dir, step, room.radius) >= step;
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
    // Far off to one side: a side step that way, where one fits, rather than a turn
    // on the spot (people in a crowd step aside; a turn swings the body round a foot).
    if (std::abs(err) > vw.turn_on_spot && std::abs(err) < kPi - vw.turn_on_spot &&
        side_step_fits(wk, room, root, err)) {
      wk.command = err > 0 ? WalkCommand::side_left : WalkCommand::side_right;
      wk.turn_request = 0;
      wk.cadence = vw.cadence0;  // brisk, whatever the pace asked: at a jam's slow cadence one took 3 s
      return;
    }
    // Turn on the spot first, then set off, when far off course, or when the first
    // step along the present heading does not fit (small errors are otherwise
    // corrected at the first footfalls).
    if (std::abs(err) > vw.turn_on_spot || fitting_step(wk, room, heading_after_turn(wk, root), wk.step_length,
                                                        shortest_step(vw, wk.gait->leg_length)) <= 0) {
      wk.command = WalkCommand::stop;
      wk.turn_request = turn_that_fits(wk, room, heading_after_turn(wk, root), err);
      // Neither a step nor the turn fits (pressed against a wall, hemmed in): a side
      // step, the way of the request first, else the other, where one fits.
      if (wk.turn_request == 0) {
        const float first = err >= 0 ? 1.0f : -1.0f;
        for (const float side : {first, -first})
          if (side_step_fits(wk, room, root, side)) {
            wk.command = side > 0 ? WalkCommand::side_left : WalkCommand::side_right;
            wk.cadence = vw.cadence0;
            break;
          }
      }
      return;
    }
    walk_on(wk, room, heading_after_turn(wk, root), 0, vw);
    return;
  }
  const bool on_the_spot = wk.step.kind == WalkStep::Kind::pivot;
  if (on_the_spot) {  // turning on the spot: keep turning to the target, then go or stay
    if (speed < vw.start_speed) {
      // Asked to stand: the turn under way ends and no other begins. (Turning on
      // towards the faint, shifting requests of a jam swung people back and forth
      // round their feet, into walls and into each other: docs/crowds.md §8.)
      wk.command = WalkCommand::stop;
      wk.turn_request = 0;
      return;
    }
    const float turn = std::abs(err) > vw.heading_tolerance ? err : 0.0f;
    if (std::abs(err) <= vw.turn_on_spot) {
      set_pace(wk, vw, speed);
      walk_on(wk, room, heading_after_turn(wk, root), turn, vw);
    } else {
      wk.command = WalkCommand::stop;
      wk.turn_request = turn_that_fits(wk, room, heading_after_turn(wk, root), turn);
    }
    return;
  }
  if (wk.step.kind == WalkStep::Kind::start || wk.step.kind == WalkStep::Kind::cycle) {
    // Going on to the footfall and then stopping would take the body into someone
    // (where they are now) or a wall: halt within the step (Walker::halt).
    const float need = systems::stopping_distance(wk);
    const float moving = std::hypot(room.velocity.x, room.velocity.y);
    float free = room.request != nullptr ? room.request->ahead : std::numeric_limits<float>::infinity();
    if (moving > 0.05f && room.obstacles != nullptr && !room.obstacles->empty())
      free = std::min(free, clear_run(*room.obstacles, room.position, room.velocity / moving, need, room.radius));
    if (free < need - 0.01f) {
      wk.halt = true;
      wk.command = WalkCommand::stop;
      wk.turn_request = 0;
      return;
    }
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
  auto clearance = [&](glm::vec2 q) { return wall_clearance(obstacles, edges, q); };
  // Samples 2 cm apart: a body of 0.2 m radius cannot pass a wall between two.
  const float start = clearance(from), allowed = std::min(radius, start);
  const int n = std::max(1, static_cast<int>(std::ceil(length / 0.02f)));
  for (int i = 1; i <= n; ++i) {
    const float t = length * static_cast<float>(i) / static_cast<float>(n);
    if (clearance(from + dir * t) < allowed) return length * static_cast<float>(i - 1) / static_cast<float>(n);
  }
  return length;
}

void realise_velocity_system(ecs::Query<Walker, const RootTransform, const RequestedVelocity, VelocityWalker,
                                        const CrowdMember, const CrowdMotion>
                                 people,
                             ecs::OptRes<const CrowdScene> scene, ecs::Res<const ecs::Time> time) {
  const ObstacleSet* obstacles = scene ? &scene->obstacles : nullptr;
  const float dt = static_cast<float>(time->dt);
  people.par_each(
      [obstacles, dt](Walker& wk, const RootTransform& root, const RequestedVelocity& rv, VelocityWalker& vw,
                      const CrowdMember& m, const CrowdMotion& mo) {
        if (!wk.gait) return;
        glm::vec2 v = m.phase == CrowdPhase::moving ? rv.value : glm::vec2(0.0f);
        const float preferred = std::hypot(rv.preferred.x, rv.preferred.y);
        if (m.phase == CrowdPhase::moving && std::hypot(v.x, v.y) < vw.start_speed && preferred >= vw.start_speed) {
          vw.held += dt;
          if (vw.held >= vw.patience) v = rv.preferred * (std::min(preferred, vw.held_speed) / preferred);
        } else {
          vw.held = 0;
        }
        const Room room{obstacles, mo.position, mo.velocity, m.radius + 0.02f, rv.room, &rv};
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
