// ORCA's half-planes and linear programs (see orca.hpp for the model and the paper).
// Written from the paper's description: the truncated velocity obstacle's nearest
// boundary point is found from the three parts of its boundary (the cut-off arc and
// the two legs), and both programs are incremental (Seidel-style: each new
// constraint either holds at the current optimum or the new optimum lies on it,
// which is a program of one dimension less).
#include "systems/crowd/orca.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include "components/floor_plan.hpp"
#include "ecs/thread_pool.hpp"

namespace simhuman::crowd {

namespace {

float cross(glm::vec2 a, glm::vec2 b) { return a.x * b.y - a.y * b.x; }

// The half-plane {v : v·n ≥ point·n}, n a unit normal (the permitted side).
OrcaLine line_with_normal(glm::vec2 n, glm::vec2 point) { return {point, {n.y, -n.x}}; }

// How far v lies outside the half-plane, m/s (≤ 0 inside).
float violation(const OrcaLine& l, glm::vec2 v) { return cross(l.direction, l.point - v); }

// Parallel lines: no intersection to bound the interval with. The tolerance is in
// m/s; it keeps a line that repeats an earlier one (two edges meeting at a corner,
// within rounding) from being judged infeasible.
constexpr float parallel_eps = 1e-6f;
constexpr float feasible_eps = 1e-5f;

// Linear program 1: on line `li`, inside the disc and the lines before it, the
// point nearest `target` (or furthest along the unit direction `target`).
bool program1(std::span<const OrcaLine> lines, std::size_t li, float max_speed, glm::vec2 target, bool maximise,
              glm::vec2& result) {
  const OrcaLine& l = lines[li];
  const float pd = glm::dot(l.point, l.direction);
  const float disc = pd * pd + max_speed * max_speed - glm::dot(l.point, l.point);
  if (disc < 0) return false;  // the line misses the speed disc
  const float root = std::sqrt(disc);
  float lo = -pd - root, hi = -pd + root;  // point + t·direction, t in [lo, hi]
  for (std::size_t j = 0; j < li; ++j) {
    // Line j holds where b + t·a ≥ 0.
    const float a = cross(lines[j].direction, l.direction);
    const float b = cross(lines[j].direction, l.point - lines[j].point);
    if (std::fabs(a) <= parallel_eps) {
      if (b < -feasible_eps) return false;
      continue;
    }
    const float t = -b / a;
    if (a > 0)
      lo = std::max(lo, t);
    else
      hi = std::min(hi, t);
    if (lo > hi) return false;
  }
  float t;
  if (maximise)
    t = glm::dot(target, l.direction) > 0 ? hi : lo;
  else
    t = std::clamp(glm::dot(l.direction, target - l.point), lo, hi);
  result = l.point + t * l.direction;
  return true;
}

// The agent's stable number: its id, or its index when it has none.
std::uint32_t who(std::span<const OrcaAgent> agents, std::size_t i) {
  const std::uint32_t id = agents[i].id;
  return id == OrcaAgent::kIndexId ? static_cast<std::uint32_t>(i) : id;
}

// The preferred velocity turned clockwise by 0.2–0.3 rad, the angle a fixed
// function of the agent's number (see orca_velocity in orca.hpp).
glm::vec2 keep_right(glm::vec2 v, std::uint32_t i) {
  const float angle = 0.2f + 0.1f * person_fraction(static_cast<std::uint32_t>(i));
  // Taylor series (to float precision at these angles), the same on every machine.
  const float a2 = angle * angle;
  const float c = 1 - a2 / 2 * (1 - a2 / 12 * (1 - a2 / 30)), s = angle * (1 - a2 / 6 * (1 - a2 / 20 * (1 - a2 / 42)));
  return {c * v.x + s * v.y, -s * v.x + c * v.y};
}

void append_agent_lines(std::size_t i, std::span<const OrcaAgent> agents, std::span<const GridNeighbour> neighbours,
                        float time_horizon, float dt, std::vector<OrcaLine>& lines) {
  const OrcaAgent& self = agents[i];
  const float inv_tau = 1.0f / time_horizon, inv_dt = 1.0f / dt;
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    const std::uint32_t other_index = neighbours[j].index;
    const OrcaAgent& other = agents[other_index];
    const glm::vec2 p = other.position - self.position;  // relative position
    const glm::vec2 v = self.velocity - other.velocity;  // relative velocity
    const float r = self.radius + other.radius;
    const float d2 = neighbours[j].distance_sq, r2 = r * r;
    glm::vec2 u, n;  // u: from v to the velocity obstacle's nearest boundary point; n: its outward normal
    if (d2 > r2) {
      // Velocity obstacle for τ: the cone from 0 over the disc (p, r), cut off by
      // the disc (p/τ, r/τ). w: from the cut-off disc's centre to v.
      const glm::vec2 w = v - p * inv_tau;
      const float w2 = glm::dot(w, w), wp = glm::dot(w, p);
      if (wp < 0 && wp * wp > r2 * w2) {
        // v is in the wedge, seen from the cut-off's centre, of the arc between the
        // tangent points (the angle to −p under acos(r/|p|)): the arc is nearest.
        const float wl = std::sqrt(w2);
        n = w / wl;
        u = n * (r * inv_tau - wl);
      } else {
        // A leg is nearest: the one on v's side of p (the right one on a tie). The
        // legs are p turned by ±asin(r/|p|), scaled to unit length.
        const float leg = std::sqrt(d2 - r2);
        glm::vec2 dir;
        if (cross(p, v) > 0) {
          dir = glm::vec2(p.x * leg - p.y * r, p.x * r + p.y * leg) / d2;
          n = glm::vec2(-dir.y, dir.x);
        } else {
          dir = glm::vec2(p.x * leg + p.y * r, -p.x * r + p.y * leg) / d2;
          n = glm::vec2(dir.y, -dir.x);
        }
        u = dir * glm::dot(v, dir) - v;
      }
    } else {
      // Already overlapping: the velocity obstacle of one step (the disc (p/dt,
      // r/dt)), so the pair separates within dt, as the paper prescribes.
      const glm::vec2 w = v - p * inv_dt;
      const float wl = glm::length(w);
      if (wl > 1e-6f)
        n = w / wl;
      else if (d2 > 0)
        n = -p / std::sqrt(d2);
      else  // the same point: part by number, each the opposite way
        n = glm::vec2(who(agents, i) < who(agents, other_index) ? -1.0f : 1.0f, 0.0f);
      u = n * (r * inv_dt - wl);
    }
    // Reciprocity: this agent takes half of u, trusting the other with the rest.
    lines.push_back(line_with_normal(n, self.velocity + 0.5f * u));
  }
}

// A stuck agent's way out (orca_velocity): a rotation (cos, sin) by an angle that
// looks random but is a function of the agent's number and position alone, so it is
// the same on any thread and changes as soon as the agent has moved. Drawn from a
// hash as a point in the square, normalised: portable (no libm), and any angle can
// come out.
glm::vec2 unstick_turn(std::uint32_t i, glm::vec2 position) {
  std::uint32_t h = i * 0x9E3779B1u;
  h ^= std::bit_cast<std::uint32_t>(position.x) * 0x85EBCA77u;
  h ^= std::bit_cast<std::uint32_t>(position.y) * 0xC2B2AE3Du;
  h ^= h >> 15;  // a final mix (as in murmur3) so nearby positions spread
  h *= 0x2C1B3C6Du;
  h ^= h >> 13;
  const glm::vec2 q(static_cast<float>(h & 0xFFFFu) / 32768.0f - 1.0f, static_cast<float>(h >> 16) / 32768.0f - 1.0f);
  const float len = glm::length(q);
  return len > 1e-3f ? q / len : glm::vec2(-1.0f, 0.0f);
}

// An agent that wants to walk (faster than stuck_walk, m/s; not one arriving at its
// goal, which should wait for room) is stuck below stuck_fraction of that speed.
constexpr float stuck_walk = 0.5f, stuck_fraction = 0.25f;

// A neighbour goes the agent's way when its velocity is within 45° of the agent's
// preferred one (cos 45° ≈ 0.7); under `standing` m/s it stands.
constexpr float same_way = 0.7f, standing = 0.1f;

}  // namespace

std::size_t orca_linear_program2(std::span<const OrcaLine> lines, float max_speed, glm::vec2 target,
                                 bool maximise_direction, glm::vec2& result) {
  if (maximise_direction)
    result = target * max_speed;
  else if (glm::dot(target, target) > max_speed * max_speed)
    result = glm::normalize(target) * max_speed;
  else
    result = target;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (violation(lines[i], result) <= 0) continue;
    const glm::vec2 before = result;
    if (!program1(lines, i, max_speed, target, maximise_direction, result)) {
      result = before;
      return i;
    }
  }
  return lines.size();
}

void orca_linear_program3(std::span<const OrcaLine> lines, std::size_t hard, std::size_t begin, float max_speed,
                          glm::vec2& result, std::vector<OrcaLine>& projected) {
  // Unknowns (v, δ): minimise δ with violation_j(v) ≤ δ for the soft lines. Adding
  // line i that the current optimum breaks by more than δ puts the new optimum on
  // violation_i(v) = δ; there δ is violation_i itself, so the sub-problem is 2-D:
  // make violation_i as small as possible (go furthest along line i's normal) while
  // no earlier soft line is broken more than line i (a half-plane each, bounded by
  // the line where the two violations are equal) and the hard lines hold.
  float worst = 0;
  for (std::size_t i = begin; i < lines.size(); ++i) {
    if (violation(lines[i], result) <= worst) continue;
    const OrcaLine& li = lines[i];
    const glm::vec2 ni(-li.direction.y, li.direction.x);
    const float ci = glm::dot(li.point, ni);
    projected.assign(lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(hard));
    for (std::size_t j = hard; j < i; ++j) {
      // violation_j ≤ violation_i  ⇔  v·(n_j − n_i) ≥ c_j − c_i
      const OrcaLine& lj = lines[j];
      const glm::vec2 nj(-lj.direction.y, lj.direction.x);
      const glm::vec2 m = nj - ni;
      const float c = glm::dot(lj.point, nj) - ci;
      const float len = glm::length(m);
      if (len < 1e-4f) {
        // Parallel and alike: one violation is the other plus a constant, which
        // here (j broken by no more than δ < violation_i) is never positive.
        if (c <= 0) continue;
        return;  // rounding has made the program inconsistent: keep the result
      }
      const glm::vec2 n = m / len;
      projected.push_back(line_with_normal(n, n * (c / len)));
    }
    const glm::vec2 before = result;
    // Failure is rounding (the optimum is feasible by construction): keep the last.
    if (orca_linear_program2(projected, max_speed, ni, true, result) < projected.size()) result = before;
    worst = violation(li, result);
  }
}

float orca_obstacle_range(const OrcaAgent& a, const OrcaSettings& settings) {
  return a.max_speed * settings.obstacle_time_horizon + a.radius;
}

std::size_t orca_lines(std::size_t i, std::span<const OrcaAgent> agents, const SpatialGrid& grid,
                       const ObstacleSet& obstacles, const OrcaSettings& settings, float dt, OrcaScratch& scratch) {
  const OrcaAgent& self = agents[i];
  std::vector<OrcaLine>& lines = scratch.lines;
  lines.clear();
  // Room for the most lines there can be (every wall edge, two per neighbour) and
  // for the 3-D program's copies of them, so a warm scratch never grows again.
  const std::size_t k = static_cast<std::size_t>(std::max(0, settings.max_neighbours));
  if (scratch.edges.capacity() < obstacles.edges().size()) scratch.edges.reserve(obstacles.edges().size());
  if (const std::size_t most = obstacles.edges().size() + 2 * k; lines.capacity() < most) {
    lines.reserve(most);
    scratch.projected.reserve(most);
  }
  if (scratch.neighbours.size() < k) scratch.neighbours.resize(k);

  // Walls. The velocity obstacle of an edge within the horizon τ is the edge's
  // capsule (the edge grown by the radius), relative to the agent, seen from every
  // time up to τ; its boundary point nearest velocity 0 is the capsule's nearest
  // point over τ, so the half-plane says: towards the edge's nearest point q, no
  // faster than (|q − p| − r)/τ. The gap then shrinks at most by dt/τ of itself per
  // step (distance to a segment is convex), so an agent never reaches a wall.
  if (!obstacles.empty() && settings.obstacle_time_horizon > 0) {
    const float range = orca_obstacle_range(self, settings);
    const float inv_tau = 1.0f / settings.obstacle_time_horizon;
    obstacles.edges_near(self.position, range, scratch.edges);
    const std::span<const ObstacleSet::Edge> edges = obstacles.edges();
    for (const std::uint32_t edge : scratch.edges) {
      const ObstacleSet::Edge& e = edges[edge];
      const glm::vec2 rel = self.position - e.a;
      // Behind the edge (on its solid side): the edges facing the agent bound the
      // same solid, nearer.
      if (cross(e.direction, rel) > 0) continue;
      const float t = glm::dot(rel, e.direction);
      // Nearest point the corner a, which the previous edge also has as its nearest
      // and faces: the same half-plane, kept once (from the previous edge).
      if (t <= 0 && e.convex_a && glm::dot(rel, e.prev_direction) >= 0 && cross(e.prev_direction, rel) <= 0) continue;
      const glm::vec2 q = t <= 0 ? e.a : (t >= e.length ? e.b : e.a + t * e.direction);
      const glm::vec2 away = self.position - q;
      const float d2 = glm::dot(away, away);
      if (d2 >= range * range) continue;
      const float d = std::sqrt(d2);
      const glm::vec2 n = d > 1e-6f ? away / d : glm::vec2(e.direction.y, -e.direction.x);
      // Already overlapping (d < r): leave, but at no more than half speed, so the
      // walls' half-planes stay jointly feasible in a tight spot.
      const float c = std::min(-(d - self.radius) * inv_tau, 0.5f * self.max_speed);
      lines.push_back(line_with_normal(n, n * c));
    }
  }
  const std::size_t obstacle_lines = lines.size();

  // Neighbours: first the contact lines (hard, like the walls), then ORCA's (soft
  // in the 3-D program).
  const std::size_t m = grid.nearest(self.position, settings.neighbour_distance, k, i, scratch.neighbours);
  scratch.neighbour_count = m;
  const std::span<const GridNeighbour> neighbours = std::span(scratch.neighbours).first(m);
  // Contacts: never close more than half of the gap to a neighbour (less the
  // allowed compression) within one step; the neighbour closes at most the other
  // half, so the pair cannot overlap by more than the compression, whatever the
  // 3-D program does. Only neighbours reachable within the step need one.
  const float half_step = 1.0f / (2 * dt);
  for (const GridNeighbour& nb : neighbours) {
    const OrcaAgent& other = agents[nb.index];
    const float d = std::sqrt(nb.distance_sq);
    const float gap = d - self.radius - other.radius + orca_compression;
    if (gap * half_step >= self.max_speed) continue;
    const glm::vec2 n = d > 1e-6f ? (self.position - other.position) / d
                                  : glm::vec2(who(agents, i) < who(agents, nb.index) ? -1.0f : 1.0f, 0.0f);
    lines.push_back(line_with_normal(n, n * (-std::max(gap, 0.0f) * half_step)));
  }
  const std::size_t hard = lines.size();
  append_agent_lines(i, agents, neighbours, settings.time_horizon, dt, lines);
  scratch.obstacle_lines = obstacle_lines;
  return hard;
}

float weidmann_fraction(float rho) {
  if (!(rho > 0)) return 1.0f;
  if (rho >= 5.4f) return 0.0f;
  return 1.0f - std::exp(-1.913f * (1.0f / rho - 1.0f / 5.4f));
}

float orca_local_density(std::size_t i, std::span<const OrcaAgent> agents, const SpatialGrid& grid,
                         const ObstacleSet& obstacles, const OrcaSettings& settings,
                         std::vector<std::uint32_t>& edges) {
  const float r = settings.density_radius;
  if (!(r > 0)) return 0.0f;
  const OrcaAgent& self = agents[i];
  const float p2 = glm::dot(self.preferred, self.preferred);
  const glm::vec2 c = p2 > 1e-8f ? self.position + self.preferred * (0.5f * r / std::sqrt(p2)) : self.position;
  std::size_t count = 0;
  // Those going its way (within 45°, or standing): the diagram is a one-way flow's,
  // and people crossing or coming towards it are ORCA's to avoid, not a queue.
  const float pl = std::sqrt(p2);
  grid.for_each_near(c, r, [&](std::size_t j, float) {
    const glm::vec2 v = agents[j].velocity;
    if (j != i && glm::dot(v, self.preferred) >= same_way * glm::length(v) * pl) ++count;
  });
  // The disc's part on the open side of the nearest wall: the people are spread
  // over that, not over the wall (a corridor's edge would otherwise look half empty).
  float h = r;
  obstacles.edges_near(c, r, edges);
  for (const std::uint32_t k : edges) {
    const ObstacleSet::Edge& e = obstacles.edges()[k];
    // Only edges facing the centre: a wall's far side, and the back of a wall
    // segment solid on both sides, bound the same solid nearer.
    if (cross(e.direction, c - e.a) > 0) continue;
    h = std::min(h, distance_to_segment(e.a, e.b, c));
  }
  const float cut = r * r * std::acos(h / r) - h * std::sqrt(std::max(0.0f, r * r - h * h));
  const float disc = glm::pi<float>() * r * r;
  const float open = std::max(disc - cut, 0.25f * disc);
  return static_cast<float>(count) / open;
}

glm::vec2 orca_velocity(std::size_t i, std::span<const OrcaAgent> agents, const SpatialGrid& grid,
                        const ObstacleSet& obstacles, const OrcaSettings& settings, float dt, OrcaScratch& scratch) {
  const std::size_t hard = orca_lines(i, agents, grid, obstacles, settings, dt, scratch);
  const std::span<const OrcaLine> lines = scratch.lines;
  const OrcaAgent& self = agents[i];
  glm::vec2 preferred = self.preferred;
  // The density filter: where it is crowded people walk as slowly as Weidmann's
  // diagram says, each in proportion to its own free speed.
  const float limit = self.max_speed *
                      weidmann_fraction(orca_local_density(i, agents, grid, obstacles, settings, scratch.edges));
  if (glm::dot(preferred, preferred) > limit * limit) preferred = glm::normalize(preferred) * limit;
  if (std::all_of(lines.begin(), lines.end(), [&](const OrcaLine& l) { return violation(l, preferred) <= 0; }))
    return preferred;
  // Keep right only when someone ahead does not go its way (comes towards it,
  // crosses, stands): turning right in a flow that goes one way herds everyone
  // against the right-hand wall.
  bool oncoming = false;
  for (const GridNeighbour& nb : std::span(scratch.neighbours).first(scratch.neighbour_count)) {
    const OrcaAgent& other = agents[nb.index];
    const float vj = glm::length(other.velocity);
    if (glm::dot(other.position - self.position, preferred) > 0 &&
        (glm::dot(other.velocity, preferred) < same_way * vj * glm::length(preferred) || vj < standing)) {
      oncoming = true;
      break;
    }
  }
  const glm::vec2 aim = oncoming ? keep_right(preferred, who(agents, i)) : preferred;
  glm::vec2 result;
  const std::size_t failed = orca_linear_program2(lines, self.max_speed, aim, false, result);
  // Stuck (well under the preferred speed although the program is feasible) among
  // others: wedged, typically where two flows meet, so aim somewhere else instead.
  // (Alone against a wall there is nothing to shuffle.)
  const float preferred2 = glm::dot(preferred, preferred);
  if (failed == lines.size() && scratch.neighbour_count > 0 && preferred2 > stuck_walk * stuck_walk &&
      glm::dot(result, result) < stuck_fraction * stuck_fraction * preferred2) {
    glm::vec2 other;
    const glm::vec2 turn = unstick_turn(who(agents, i), self.position), t = aim;
    if (orca_linear_program2(lines, self.max_speed, {turn.x * t.x - turn.y * t.y, turn.y * t.x + turn.x * t.y}, false,
                             other) == lines.size())
      return other;
  }
  if (failed == lines.size()) return result;
  // Least violation of the soft lines. Normally the walls and contacts stay hard;
  // if they cannot all hold (an agent already pressed into a wall, or wedged), the
  // contacts turn soft too, and if the walls alone cannot, everything does.
  const std::size_t keep = failed >= hard ? hard : (failed >= scratch.obstacle_lines ? scratch.obstacle_lines : 0);
  orca_linear_program3(lines, keep, failed, self.max_speed, result, scratch.projected);
  return result;
}

float orca_grid_cell(const OrcaSettings& settings) { return std::max(0.25f, settings.neighbour_distance / 3); }

void orca_step(std::span<const OrcaAgent> agents, std::span<glm::vec2> out, const ObstacleSet& obstacles,
               const OrcaSettings& settings, float dt, OrcaStepScratch& scratch, ecs::ThreadPool* pool,
               std::span<const std::uint32_t> only) {
  if (out.size() < agents.size()) throw std::invalid_argument("orca_step: out is smaller than agents");
  const std::size_t n = only.empty() ? agents.size() : only.size();
  for (const std::uint32_t i : only)
    if (i >= agents.size())
      throw std::out_of_range("orca_step: index " + std::to_string(i) + " in `only` is past the " +
                              std::to_string(agents.size()) + " agents");
  scratch.grid.build(
      agents.size(), [agents](std::size_t i) { return agents[i].position; }, orca_grid_cell(settings));
  // Chunks of agents, each with its own scratch: a few chunks per thread, so one
  // slow chunk (a dense spot) does not keep the others waiting.
  const unsigned threads = pool != nullptr ? pool->size() : 1;
  const std::size_t parts = std::size_t{8} * threads;
  const std::size_t grain = threads > 1 ? std::max<std::size_t>(64, (n + parts - 1) / parts)
                                        : std::max<std::size_t>(n, 1);
  const std::size_t chunks = n == 0 ? 0 : (n + grain - 1) / grain;
  if (scratch.chunks.size() < std::max<std::size_t>(chunks, 1)) scratch.chunks.resize(std::max<std::size_t>(chunks, 1));
  auto run = [&](std::size_t begin, std::size_t end) {
    OrcaScratch& s = scratch.chunks[begin / grain];
    for (std::size_t k = begin; k < end; ++k) {
      const std::size_t i = only.empty() ? k : only[k];
      out[i] = orca_velocity(i, agents, scratch.grid, obstacles, settings, dt, s);
    }
  };
  if (chunks <= 1)
    run(0, n);
  else
    pool->parallel_for(n, grain, run);
}

}  // namespace simhuman::crowd
