// The crowd's systems and plugin (see crowd.hpp).
#include "systems/crowd/crowd.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "ecs/thread_pool.hpp"
#include "systems/sets.hpp"

namespace simhuman::crowd {

namespace {

float length(glm::vec2 v) { return std::hypot(v.x, v.y); }
float cross2(glm::vec2 a, glm::vec2 b) { return a.x * b.y - a.y * b.x; }

void rebuild_obstacles(CrowdScene& s) {
  const FloorPlan& plan = *s.plan;
  s.solids = solid_polygons(
      plan, [&](int kind, std::size_t i) { return kind == 0 ? !s.door_open[i] : !s.exit_open[i]; },
      s.navmesh ? s.navmesh->settings().door_thickness : 0.2f);
  std::vector<PlanPolygon> all = s.solids;
  for (PlanPolygon& e : floor_edges(plan, s.exit_open)) all.push_back(std::move(e));
  s.obstacles.build(all, 1.0f);
}

// Whether segment p0..p1 crosses segment a..b (proper or touching).
bool crosses(glm::vec2 p0, glm::vec2 p1, glm::vec2 a, glm::vec2 b) {
  auto cross = [](glm::vec2 u, glm::vec2 v) { return u.x * v.y - u.y * v.x; };
  const glm::vec2 r = p1 - p0, s = b - a;
  const float den = cross(r, s);
  if (std::abs(den) < 1e-12f) return false;
  const float t = cross(a - p0, s) / den, u = cross(a - p0, r) / den;
  return t >= 0 && t <= 1 && u >= 0 && u <= 1;
}

}  // namespace

float Fire::radius_at(double t) const {
  if (t < started) return 0;
  return std::min(max_radius, radius + spread * static_cast<float>(t - started));
}

std::unique_ptr<NavQuery> NavQueryPool::take() const {
  {
    const std::lock_guard lock(mutex_);
    if (!free_.empty()) {
      auto q = std::move(free_.back());
      free_.pop_back();
      return q;
    }
  }
  return std::make_unique<NavQuery>(*mesh_);
}

void NavQueryPool::give(std::unique_ptr<NavQuery> q) const {
  const std::lock_guard lock(mutex_);
  free_.push_back(std::move(q));
}

std::vector<PlanPolygon> floor_edges(const FloorPlan& plan, const std::vector<bool>& exit_open) {
  std::vector<PlanPolygon> out;
  for (const PlanPolygon& f : plan.floor) {
    for (std::size_t i = 0, n = f.size(); i < n; ++i) {
      const glm::vec2 a = f[i], b = f[(i + 1) % n];
      const glm::vec2 d = b - a;
      const float len = length(d);
      if (len < 1e-6f) continue;
      const glm::vec2 u = d / len;
      // The parts [t0, t1] (m along the edge) that open exits lying on it take out.
      std::vector<std::pair<float, float>> cuts;
      for (std::size_t k = 0; k < plan.exits.size(); ++k) {
        if (k < exit_open.size() && !exit_open[k]) continue;
        const PlanExit& e = plan.exits[k];
        auto off = [&](glm::vec2 p) { return std::abs(u.x * (p.y - a.y) - u.y * (p.x - a.x)); };
        if (off(e.a) > 0.3f || off(e.b) > 0.3f) continue;  // not on this edge's line
        float t0 = glm::dot(e.a - a, u), t1 = glm::dot(e.b - a, u);
        if (t0 > t1) std::swap(t0, t1);
        t0 = std::max(t0, 0.0f);
        t1 = std::min(t1, len);
        if (t1 > t0) cuts.emplace_back(t0, t1);
      }
      std::sort(cuts.begin(), cuts.end());
      float from = 0;
      for (auto [t0, t1] : cuts) {
        if (t0 > from + 1e-4f) out.push_back({a + from * u, a + t0 * u});
        from = std::max(from, t1);
      }
      if (len > from + 1e-4f) out.push_back({a + from * u, b});
    }
  }
  return out;
}

CrowdScene make_crowd_scene(std::shared_ptr<const FloorPlan> plan, const CrowdSettings& settings) {
  CrowdScene s;
  s.settings = settings;
  s.plan = std::move(plan);
  const FloorPlan& p = *s.plan;
  NavMeshSettings nav;
  nav.agent_radius = settings.agent_radius;
  s.navmesh = std::make_unique<NavMesh>(p, nav);
  s.queries = std::make_unique<NavQueryPool>(*s.navmesh);
  for (const PlanDoor& d : p.doors) s.door_open.push_back(d.open);
  for (const PlanExit& e : p.exits) s.exit_open.push_back(e.open);
  s.event_order.resize(p.events.size());
  for (std::size_t i = 0; i < p.events.size(); ++i) s.event_order[i] = i;
  std::stable_sort(s.event_order.begin(), s.event_order.end(),
                   [&](std::size_t a, std::size_t b) { return p.events[a].time < p.events[b].time; });
  rebuild_obstacles(s);
  std::vector<PlanPolygon> lines;
  lines.reserve(p.exits.size());
  for (std::size_t k = 0; k < p.exits.size(); ++k) {
    if (p.exits[k].a == p.exits[k].b) continue;  // no line, no edges (ObstacleSet skips it)
    lines.push_back({p.exits[k].a, p.exits[k].b});
    s.exit_of_edge.insert(s.exit_of_edge.end(), 2, static_cast<std::uint32_t>(k));
  }
  s.exit_lines = ObstacleSet(lines, 2.0f);
  return s;
}

// ---- crowd.events ------------------------------------------------------------------

void crowd_events_system(ecs::Res<CrowdScene> scene, ecs::Res<const ecs::Time> time) {
  advance_plan(*scene, time->sim_time);
}

void advance_plan(CrowdScene& s, double now) {
  const FloorPlan& plan = *s.plan;
  bool openings_changed = false;
  while (s.next_event < s.event_order.size()) {
    const PlanEvent& e = plan.events[s.event_order[s.next_event]];
    if (e.time > now) break;
    ++s.next_event;
    if (e.kind == PlanEvent::Kind::fire) {
      s.fires.push_back(Fire{e.position, e.radius, e.spread, e.max_radius, e.time});
      s.last_fire_update = -1e9;  // block its first reach now
      continue;
    }
    const bool open = e.kind == PlanEvent::Kind::open_door;
    if (const int d = find_named(plan.doors, e.target); d >= 0) {
      s.door_open[static_cast<std::size_t>(d)] = open;
      s.navmesh->set_door_open(static_cast<std::size_t>(d), open);
    } else if (const int x = find_named(plan.exits, e.target); x >= 0) {
      s.exit_open[static_cast<std::size_t>(x)] = open;
      s.navmesh->set_exit_open(static_cast<std::size_t>(x), open);
    }
    openings_changed = true;
  }
  if (!s.fires.empty() && now - s.last_fire_update >= s.settings.fire_update) {
    std::vector<BlockedCircle> circles;
    for (const Fire& f : s.fires) circles.push_back({f.centre, f.radius_at(now)});
    s.navmesh->set_blocked_circles(circles);
    s.last_fire_update = now;
  }
  if (openings_changed) rebuild_obstacles(s);
}

// ---- crowd.navigate ----------------------------------------------------------------

namespace {

struct NavContext {
  const CrowdScene& scene;
  double now;
  float dt;
  std::uint64_t version;
};

// How far a ray from p along the unit u goes before it meets an obstacle edge (at
// most `range`).
float ray_to_wall(const ObstacleSet& obstacles, glm::vec2 p, glm::vec2 u, float range) {
  thread_local std::vector<std::uint32_t> edges;
  obstacles.edges_near(p + u * (0.5f * range), 0.5f * range, edges);
  float best = range;
  for (const std::uint32_t k : edges) {
    const ObstacleSet::Edge& e = obstacles.edges()[k];
    const glm::vec2 d = e.b - e.a;
    const float den = u.x * d.y - u.y * d.x;
    if (std::abs(den) < 1e-9f) continue;
    const glm::vec2 w = e.a - p;
    const float t = (w.x * d.y - w.y * d.x) / den, s = (w.x * u.y - w.y * u.x) / den;
    if (t > 1e-3f && s >= 0 && s <= 1) best = std::min(best, t);
  }
  return best;
}

// Spreads a crowd over the width of the corners it turns (the navigation mesh's
// shortest paths all hug the same inner edge, where a crowd would jam): each inner
// corner of a path moves away from the wall corner it turns round, into the open,
// by at most three quarters of the room there (less a body width) and at most
// corner_spread. The first corner keeps the person's lane: it moves as far as the
// person now is from the wall it walks along, so the crowd turns over its width
// without crossing; later corners move by the person's own fraction (a hash of its
// id) of the room.
void spread_corners(const CrowdScene& s, std::uint32_t id, std::vector<glm::vec2>& corners) {
  const float most = s.settings.corner_spread;
  if (!(most > 0) || corners.size() < 3) return;
  const float body = 2 * s.settings.agent_radius;
  // The mesh rounds a wall's corner with a few vertices close together: one corner
  // each, to move as one.
  std::size_t kept = 1;
  for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
    if (kept > 1 && glm::distance(corners[kept - 1], corners[k]) < body)
      corners[kept - 1] = 0.5f * (corners[kept - 1] + corners[k]);
    else
      corners[kept++] = corners[k];
  }
  corners[kept++] = corners.back();
  corners.resize(kept);
  const float share = person_fraction(id);
  const glm::vec2 from = corners[0];
  thread_local std::vector<std::uint32_t> near;
  for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
    const glm::vec2 at = corners[k];
    // The wall corner it turns round: the nearest wall point.
    s.obstacles.edges_near(at, body + 0.1f, near);
    float nearest = std::numeric_limits<float>::max();
    glm::vec2 q{0.0f};
    for (const std::uint32_t e : near) {
      const ObstacleSet::Edge& w = s.obstacles.edges()[e];
      const glm::vec2 c = closest_on_segment(w.a, w.b, at);
      if (const float d = glm::distance(c, at); d < nearest) {
        nearest = d;
        q = c;
      }
    }
    if (near.empty() || nearest < 1e-4f) continue;
    const glm::vec2 u = (at - q) / nearest;
    // Only outwards of the turn (the way in and the way on both bend round q).
    const glm::vec2 bend = (corners[k - 1] - at) + (corners[k + 1] - at);
    if (glm::dot(u, bend) >= 0) continue;
    const float room = ray_to_wall(s.obstacles, at, u, 2 * most + body);
    const float cap = std::min(most, 0.75f * std::max(0.0f, room - body));
    float move = share * cap;
    if (k == 1) {
      // The wall it walks along: the one beside q that it is level with.
      for (const std::uint32_t e : near) {
        const ObstacleSet::Edge& w = s.obstacles.edges()[e];
        const float t = glm::dot(from - w.a, w.direction);
        if (distance_to_segment(w.a, w.b, q) > 1e-3f || t < 0 || t > w.length) continue;
        const float lane = std::abs(cross2(w.direction, from - w.a)) - std::abs(cross2(w.direction, at - w.a));
        const float slant = std::max(0.3f, std::abs(cross2(w.direction, u)));
        move = std::clamp(lane / slant, 0.0f, cap);
        break;
      }
    }
    corners[k] = at + u * move;
  }
}

// Plans m's path to where it goes next: its goal's next waypoint, the goal's exit,
// or the nearest open exit.
void plan_path(const NavContext& c, const CrowdMember& m, glm::vec2 at, NavPath& path) {
  const FloorPlan& plan = *c.scene.plan;
  const CrowdSettings& cs = c.scene.settings;
  auto q = c.scene.queries->take();
  std::optional<Path> p;
  const PlanGoal* goal = m.goal != CrowdMember::kNoGoal ? &plan.goals[m.goal] : nullptr;
  if (goal && m.waypoint < goal->waypoints.size()) {
    path.target = goal->waypoints[m.waypoint];
    p = q->find_path(at, path.target);
  } else if (goal && !goal->exit.empty()) {
    const int x = find_named(plan.exits, goal->exit);
    if (x >= 0) {
      const PlanExit& e = plan.exits[static_cast<std::size_t>(x)];
      path.target = 0.5f * (e.a + e.b);
      p = q->find_path(at, path.target);
    }
  } else {
    std::vector<std::size_t> open;
    for (std::size_t i = 0; i < c.scene.exit_open.size(); ++i)
      if (c.scene.exit_open[i]) open.push_back(i);
    if (!open.empty())
      if (auto ep = q->path_to_nearest_exit(at, open)) {
        const PlanExit& e = plan.exits[ep->exit];
        path.target = 0.5f * (e.a + e.b);
        p = std::move(ep->path);
      }
  }
  c.scene.queries->give(std::move(q));
  path.mesh_version = static_cast<std::uint32_t>(c.version);
  // Staggered by person, so a crowd does not replan all in one tick.
  path.replan_in = cs.replan_interval * (1.0f + static_cast<float>(m.id % 16) / 16.0f);
  if (!p) {
    path.corners.clear();
    path.valid = false;
    path.reaches = false;
    path.replan_in = 1.0f;  // off the mesh or nowhere to go: look again soon
    return;
  }
  path.corners = std::move(p->corners);
  spread_corners(c.scene, m.id, path.corners);
  path.next = path.corners.size() > 1 ? 1u : 0u;
  path.reaches = p->reached;
  path.valid = true;
}

bool heading_out(const CrowdScene& s, const CrowdMember& m) {
  if (m.goal == CrowdMember::kNoGoal) return true;
  const PlanGoal& g = s.plan->goals[m.goal];
  return m.waypoint >= g.waypoints.size() && !g.stay;
}

// The exit whose line is nearest to p among the open ones (or −1).
int nearest_open_exit(const CrowdScene& s, glm::vec2 p) {
  int best = -1;
  float bd = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < s.plan->exits.size(); ++i) {
    if (!s.exit_open[i]) continue;
    const float d = distance_to_segment(s.plan->exits[i].a, s.plan->exits[i].b, p);
    if (d < bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// The fire whose reach (where the navigation mesh has no floor any more, and a
// little more) p is in, or null.
const Fire* fire_at(const CrowdScene& s, glm::vec2 p, double now) {
  for (const Fire& f : s.fires) {
    const float reach = f.radius_at(now) + s.settings.agent_radius + 0.3f;
    if (glm::distance(p, f.centre) < reach) return &f;
  }
  return nullptr;
}

void navigate(const NavContext& c, CrowdMember& m, const CrowdMotion& mo, NavPath& path, PreferredVelocity& pv) {
  pv.value = glm::vec2(0.0f);
  // Caught by a fire: no path starts there, so get out first, straight away from its
  // centre (setting off now if still waiting), then find a way again.
  if (m.phase == CrowdPhase::waiting || m.phase == CrowdPhase::moving)
    if (const Fire* f = fire_at(c.scene, mo.position, c.now)) {
      if (m.phase == CrowdPhase::waiting) {
        m.phase = CrowdPhase::moving;
        m.start_time = c.now;
      }
      const glm::vec2 away = mo.position - f->centre;
      const float d = length(away);
      pv.value = (d > 1e-3f ? away / d : glm::vec2(1.0f, 0.0f)) * m.free_speed;
      path.valid = false;
      return;
    }
  if (m.phase == CrowdPhase::waiting) {
    if (c.now < m.start_time) return;
    m.phase = CrowdPhase::moving;
  }
  if (m.phase != CrowdPhase::moving) return;
  const FloorPlan& plan = *c.scene.plan;
  const CrowdSettings& cs = c.scene.settings;
  const glm::vec2 at = mo.position;
  const PlanGoal* goal = m.goal != CrowdMember::kNoGoal ? &plan.goals[m.goal] : nullptr;
  // The mesh changed (a door, the fire): plan again within replan_spread, each
  // person at its own moment, so a crowd does not replan all in one tick (it
  // follows the old path meanwhile).
  if (path.valid && path.mesh_version != static_cast<std::uint32_t>(c.version)) {
    path.mesh_version = static_cast<std::uint32_t>(c.version);
    path.replan_in = std::min(path.replan_in, cs.replan_spread * static_cast<float>(m.id % 64) / 64.0f);
  }
  bool replan = !path.valid;
  path.replan_in -= c.dt;
  if (path.replan_in <= 0) replan = true;
  // A waypoint passed (the last one of a goal that stays is the exit system's).
  if (goal && m.waypoint < goal->waypoints.size() && glm::distance(at, goal->waypoints[m.waypoint]) <= goal->radius &&
      !(goal->stay && m.waypoint + 1u == goal->waypoints.size())) {
    ++m.waypoint;
    replan = true;
  }
  if (replan) plan_path(c, m, at, path);
  if (!path.valid || path.corners.empty()) return;
  // Corners passed: close enough, or beyond both the way in and the way on (past
  // the corner's two perpendiculars: pushed wide of it by others).
  const std::size_t last = path.corners.size() - 1;
  while (path.next < last) {
    const glm::vec2 k = path.corners[path.next], on = path.corners[path.next + 1];
    const glm::vec2 in = path.next > 0 ? path.corners[path.next - 1] : at;
    if (glm::distance(at, k) < cs.corner_radius || (glm::dot(at - k, on - k) > 0 && glm::dot(at - k, k - in) > 0)) {
      ++path.next;
      continue;
    }
    break;
  }
  glm::vec2 aim = path.corners[std::min<std::size_t>(path.next, last)];
  float speed = m.free_speed;
  const bool last_leg = path.next >= last;
  if (last_leg && heading_out(c.scene, m)) {
    // The path ends inside the mesh next to the exit's middle: once there, walk on
    // through its line. (Heading for the exit's point nearest to where one is
    // instead packs a wide exit's crowd against its near end: RiMEA test 15's
    // corner then takes longer than its long channel, and a two-way hallway's
    // flows cross.)
    if (const int x = nearest_open_exit(c.scene, aim); x >= 0) {
      const PlanExit& e = plan.exits[static_cast<std::size_t>(x)];
      if (glm::distance(aim, at) < 1e-3f) aim = 0.5f * (e.a + e.b);
    }
  } else if (last_leg && goal && goal->stay) {
    speed *= std::min(1.0f, glm::distance(at, aim) / cs.arrive_slow_radius);
  }
  const glm::vec2 d = aim - at;
  const float dist = length(d);
  if (dist > 1e-3f) pv.value = d * (speed / dist);
}

}  // namespace

void crowd_navigate_system(ecs::Query<CrowdMember, const CrowdMotion, NavPath, PreferredVelocity> people,
                           ecs::Res<const CrowdScene> scene, ecs::Res<const ecs::Time> time) {
  const NavContext c{*scene, time->sim_time, static_cast<float>(time->dt), scene->navmesh->version()};
  people.par_each([&](CrowdMember& m, const CrowdMotion& mo, NavPath& path,
                      PreferredVelocity& pv) { navigate(c, m, mo, path, pv); },
                  64);
}

// ---- crowd.avoid -------------------------------------------------------------------

namespace {

// Whether moving from p at velocity v for t seconds brings a body of radius r
// within r of an obstacle edge (checked here), or into another body moving at its
// own velocity (checked by room_among_people's sweep over people_reach + 2 m; 0:
// no check, the wall was hit or the body hardly moves).
bool would_hit_wall(const AvoidScratch& sc, const CrowdScene& s, std::size_t i, float t,
                    std::vector<std::uint32_t>& edges, float& people_reach) {
  const OrcaAgent& a = sc.agents[i];
  const float r = sc.body[i];
  const glm::vec2 end = a.position + a.velocity * t;
  const float reach = glm::distance(a.position, end);
  people_reach = 0;
  if (reach < 1e-3f) return false;
  s.obstacles.edges_near(0.5f * (a.position + end), 0.5f * reach + r, edges);
  // The body swept along p..end meets the edge: sample the sweep finely enough.
  const int n = std::max(2, static_cast<int>(std::ceil(reach / 0.05f)));
  for (std::uint32_t k : edges) {
    const auto& e = s.obstacles.edges()[k];
    const float now = distance_to_segment(e.a, e.b, a.position);
    for (int j = 1; j <= n; ++j) {
      const glm::vec2 q = a.position + (end - a.position) * (static_cast<float>(j) / static_cast<float>(n));
      const float d = distance_to_segment(e.a, e.b, q);
      if (d < r && d < now) return true;
    }
  }
  people_reach = reach;
  return false;
}

// How far walker i can go from about its next footfall (a quarter second on at
// its present velocity) along its new velocity before its body meets another body
// where that one is now. Not where it will be: the one ahead may stop (a walker
// can, within the rest of its step and a half step), and a follower that counted
// on its going on walked into it (tests/systems/crowd/crowd_test.cpp,
// AWalkerStopsBehindSomeoneWaitingInANarrowCorridor); a follower keeps about a
// step and a half of room, a time gap of about a second at walking pace.
// Also the nearest others within a metre (RequestedVelocity::nearby), which bound
// its moves on the spot in any direction (a turn about a foot, a side step).
float room_among_people(AvoidScratch& sc, std::size_t i, float reach, float hit_time, float hit_reach, bool& hit) {
  const OrcaAgent& a = sc.agents[i];
  constexpr std::size_t kN = RequestedVelocity::kNearby;
  // Moving, one sweep of the grid gives both the nearest kN within a metre (sorted
  // by squared distance, ties by index: what SpatialGrid::nearest returns) and the
  // free runs below.
  std::array<GridNeighbour, kN> found{};
  std::size_t count = 0;
  auto keep_nearest = [&](std::size_t j, float d2) {
    if (d2 >= 1.0f) return;
    const GridNeighbour g{d2, static_cast<std::uint32_t>(j)};
    auto before = [](const GridNeighbour& x, const GridNeighbour& y) {
      return x.distance_sq < y.distance_sq || (x.distance_sq == y.distance_sq && x.index < y.index);
    };
    if (count == kN && !before(g, found[kN - 1])) return;
    std::size_t at = count < kN ? count++ : kN - 1;
    for (; at > 0 && before(g, found[at - 1]); --at) found[at] = found[at - 1];
    found[at] = g;
  };
  // Along the avoidance's velocity; when that is too slow to walk, along the
  // preferred one, which a walker held back steps along (realise.hpp, patience).
  glm::vec2 v = sc.out[i];
  if (length(v) < kWalkerStartSpeed) v = a.preferred;
  const float speed = length(v), moving = length(a.velocity);
  const bool runs = !(speed < 1e-3f && moving < 0.05f);
  auto write_nearby = [&] {
    for (std::size_t k = 0; k < count; ++k)
      sc.nearby[i * kN + k] = glm::vec3(sc.agents[found[k].index].position, sc.body[found[k].index]);
    sc.nearby_count[i] = static_cast<std::uint8_t>(count);
  };
  // would_hit_wall's people half: the closest approach over [0, hit_time] at
  // constant velocities, only when closing, within its reach + 2 m.
  hit = false;
  const float hit_radius = hit_reach + 2.0f, hit_reach2 = hit_reach > 0 ? hit_radius * hit_radius : -1.0f;
  auto closing = [&](std::size_t j, float d2) {
    if (hit || d2 >= hit_reach2) return;
    const OrcaAgent& b = sc.agents[j];
    const glm::vec2 dp = b.position - a.position, dv = b.velocity - a.velocity;
    const float dv2 = glm::dot(dv, dv);
    const float tc = dv2 > 1e-9f ? std::clamp(-glm::dot(dp, dv) / dv2, 0.0f, hit_time) : 0.0f;
    if (tc <= 0) return;  // not getting closer
    const glm::vec2 d = dp + dv * tc;
    const float rr = sc.body[i] + sc.body[j];
    if (glm::dot(d, d) < rr * rr) hit = true;
  };
  if (!runs) {
    // Standing: no runs to sweep for, and the grid's own search is quicker.
    count = sc.orca.grid.nearest(a.position, 1.0f, kN, i, found);
    write_nearby();
    if (hit_reach2 > 0)
      sc.orca.grid.for_each_near(a.position, hit_radius, [&](std::size_t j, float d2) {
        if (j != i) closing(j, d2);
      });
    return std::numeric_limits<float>::infinity();
  }
  const glm::vec2 dir = speed > 1e-3f ? v / speed : glm::vec2(0.0f), from = a.position + a.velocity * 0.25f;
  // RequestedVelocity::ahead: along the present motion, from where it is now.
  const glm::vec2 now_dir = moving >= 0.05f ? a.velocity / moving : glm::vec2(0.0f);
  float room = std::numeric_limits<float>::infinity(), ahead = room;
  auto free_run = [&](glm::vec2 start, glm::vec2 d, std::size_t j, float& best) {
    const glm::vec2 q = sc.agents[j].position - start;
    const float rr = sc.body[i] + sc.body[j] + 0.02f;
    const float along = glm::dot(q, d), across2 = glm::dot(q, q) - along * along;
    if (along <= 0 || across2 >= rr * rr) return;  // behind, or beside the way
    best = std::min(best, std::max(0.0f, along - std::sqrt(rr * rr - across2)));
  };
  const float sweep = std::max({reach + 2.0f, 1.0f, hit_reach > 0 ? hit_radius : 0.0f});
  const float room_reach2 = (reach + 2.0f) * (reach + 2.0f);
  sc.orca.grid.for_each_near(a.position, sweep, [&](std::size_t j, float d2) {
    if (j == i) return;
    keep_nearest(j, d2);
    closing(j, d2);
    if (d2 >= room_reach2) return;
    if (speed > 1e-3f) free_run(from, dir, j, room);
    if (moving >= 0.05f) free_run(a.position, now_dir, j, ahead);
  });
  write_nearby();
  sc.ahead[i] = ahead;
  return speed > 1e-3f ? room : std::numeric_limits<float>::infinity();
}

}  // namespace

namespace {

// The avoidance's snapshot in id order: this process's people (query order in
// sc.gathered[0, nq)) and the ghosts after them. Every tie and every per-person
// choice of the kernels then falls the same whatever the order of the query (it
// shifts as people leave) and however the crowd is split over processes.
void order_by_id(AvoidScratch& sc, std::size_t nq) {
  const std::size_t n = sc.gathered.size();
  std::uint32_t top = 0;
  for (const OrcaAgent& a : sc.gathered) top = std::max(top, a.id);
  constexpr std::uint32_t none = 0xFFFFFFFFu;
  sc.slot.assign(n == 0 ? 0 : std::size_t{top} + 1, none);
  for (std::size_t k = 0; k < n; ++k) {
    std::uint32_t& at = sc.slot[sc.gathered[k].id];
    if (at != none)
      throw std::logic_error("crowd.avoid: person " + std::to_string(sc.gathered[k].id) +
                             " is both here and a ghost (or twice in one of them)");
    at = static_cast<std::uint32_t>(k);
  }
  sc.agents.clear();
  sc.body.clear();
  sc.walks.clear();
  sc.owned.clear();
  sc.at.resize(nq);
  for (const std::uint32_t k : sc.slot) {
    if (k == none) continue;
    const auto idx = static_cast<std::uint32_t>(sc.agents.size());
    sc.agents.push_back(sc.gathered[k]);
    sc.body.push_back(sc.gathered_body[k]);
    sc.walks.push_back(sc.gathered_walks[k]);
    if (k < nq) {
      sc.at[k] = idx;
      sc.owned.push_back(idx);
    }
  }
}

}  // namespace

void crowd_avoid_system(ecs::Query<const CrowdMember, const CrowdMotion, const PreferredVelocity, RequestedVelocity,
                                   ecs::Opt<const PointMover>>
                            people,
                        ecs::Res<const CrowdScene> scene, ecs::Res<const ecs::Time> time,
                        ecs::OptRes<const CrowdGhosts> ghosts, ecs::Local<AvoidScratch> scratch) {
  AvoidScratch& sc = *scratch;
  const CrowdScene& s = *scene;
  const CrowdSettings& cs = s.settings;
  sc.gathered.clear();
  sc.gathered_body.clear();
  sc.gathered_walks.clear();
  people.each([&](const CrowdMember& m, const CrowdMotion& mo, const PreferredVelocity& pv, RequestedVelocity&,
                  const PointMover* pm) {
    OrcaAgent a;
    a.position = mo.position;
    a.velocity = mo.velocity;
    a.preferred = pv.value;
    a.radius = avoidance_radius(cs, m.radius);
    // Standing people (waiting, arrived) are obstacles that do not move.
    a.max_speed = m.phase == CrowdPhase::moving ? m.free_speed : 0.0f;
    a.id = m.id;
    sc.gathered.push_back(a);
    sc.gathered_body.push_back(m.radius);
    sc.gathered_walks.push_back(pm ? 0 : 1);
  });
  const std::size_t nq = sc.gathered.size();
  if (ghosts)
    for (const Ghost& g : ghosts->people) {
      // Only where they are and go: a neighbour's own wishes and limits are its
      // process's business (the kernels read them for the agent itself alone).
      OrcaAgent a;
      a.position = g.position;
      a.velocity = g.velocity;
      a.preferred = glm::vec2(0.0f);
      a.radius = avoidance_radius(cs, g.radius);
      a.max_speed = 0;
      a.id = g.id;
      sc.gathered.push_back(a);
      sc.gathered_body.push_back(g.radius);
      sc.gathered_walks.push_back(0);
    }
  order_by_id(sc, nq);
  const std::size_t n = sc.agents.size();
  sc.out.resize(n);
  sc.brake.assign(n, 0);
  sc.room.assign(n, std::numeric_limits<float>::infinity());
  sc.ahead.assign(n, std::numeric_limits<float>::infinity());
  sc.nearby.resize(n * RequestedVelocity::kNearby);
  sc.nearby_count.assign(n, 0);
  const float dt = static_cast<float>(time->dt);
  orca_step(sc.agents, sc.out, s.obstacles, cs.orca, dt, sc.orca, people.pool(), sc.owned);
  // Walkers change their motion only at footfalls: those that would meet a wall or
  // someone before they could stand brake now (the grid orca_step built is reused).
  auto brake = [&](std::size_t b, std::size_t e) {
    thread_local std::vector<std::uint32_t> edges;
    for (std::size_t k = b; k < e; ++k) {
      const std::size_t i = sc.owned[k];
      if (!sc.walks[i]) continue;
      float people_reach = 0;
      bool hit = false;
      const bool wall = would_hit_wall(sc, s, i, cs.brake_time, edges, people_reach);
      sc.room[i] = room_among_people(sc, i, 1.5f, cs.brake_time, people_reach, hit);
      if (wall || hit) sc.brake[i] = 1;
    }
  };
  if (people.pool())
    people.pool()->parallel_for(nq, 256, brake);
  else
    brake(0, nq);
  std::size_t k = 0;
  people.each(
      [&](const CrowdMember&, const CrowdMotion&, const PreferredVelocity&, RequestedVelocity& rv, const PointMover*) {
        const std::size_t i = sc.at[k++];
        rv.value = sc.out[i];
        rv.brake = sc.brake[i] != 0;
        rv.room = sc.room[i];
        rv.ahead = sc.ahead[i];
        rv.nearby_count = sc.nearby_count[i];
        for (std::size_t j = 0; j < rv.nearby_count; ++j) rv.nearby[j] = sc.nearby[i * RequestedVelocity::kNearby + j];
        rv.preferred = sc.agents[i].preferred;
      });
}

// ---- crowd.halo --------------------------------------------------------------------

void crowd_halo_system(ecs::Query<const CrowdMember, const CrowdMotion> people, ecs::Res<const HaloLink> link,
                       ecs::Res<CrowdGhosts> ghosts, ecs::Local<std::vector<Ghost>> mine) {
  mine->clear();
  people.each([&](const CrowdMember& m, const CrowdMotion& mo) {
    if (m.phase == CrowdPhase::left) return;  // out, removed at the end of this tick
    mine->push_back({m.id, mo.position, mo.velocity, m.radius});
  });
  ghosts->people.clear();
  if (link->exchange) link->exchange(*mine, *ghosts);
}

// ---- crowd.exits -------------------------------------------------------------------

void crowd_exit_system(ecs::Query<CrowdMember, const CrowdMotion, ecs::Opt<const FootSkate>> people,
                       ecs::Res<const CrowdScene> scene, ecs::Res<CrowdStats> stats, ecs::Res<const ecs::Time> time,
                       ecs::EventWriter<PersonLeft> left, ecs::EventWriter<PersonArrived> arrived, ecs::Commands cmd,
                       ecs::Local<std::vector<std::uint32_t>> near) {
  const CrowdScene& s = *scene;
  const FloorPlan& plan = *s.plan;
  CrowdStats& st = *stats;
  if (st.exits.size() != plan.exits.size()) st.exits.resize(plan.exits.size());
  const double now = time->sim_time + time->dt;  // at the end of this tick
  people.each([&](ecs::Entity e, CrowdMember& m, const CrowdMotion& mo, const FootSkate* skate) {
    if (m.phase != CrowdPhase::moving) return;
    if (m.goal != CrowdMember::kNoGoal) {
      const PlanGoal& g = plan.goals[m.goal];
      if (g.stay && !g.waypoints.empty() && m.waypoint + 1u >= g.waypoints.size() &&
          glm::distance(mo.position, g.waypoints.back()) <= g.radius) {
        m.phase = CrowdPhase::arrived;
        m.end_time = now;
        ++st.arrived;
        st.travel_times.push_back(now - m.start_time);
        arrived.send({m.id, m.goal, now, now - m.start_time});
        return;
      }
    }
    // The exits near it, in the order of the plan (edges_near sorts them).
    const float reach = m.radius + s.settings.exit_reach;
    s.exit_lines.edges_near(mo.position, reach + 0.01f, *near);
    std::size_t last = plan.exits.size();
    for (const std::uint32_t edge : *near) {
      const std::size_t k = s.exit_of_edge[edge];
      if (k == last) continue;
      last = k;
      if (!s.exit_open[k]) continue;
      const PlanExit& x = plan.exits[k];
      if (distance_to_segment(x.a, x.b, mo.position) > reach) continue;
      m.phase = CrowdPhase::left;
      m.end_time = now;
      ExitCount& c = st.exits[k];
      ++c.count;
      if (c.first < 0) c.first = now;
      c.last = now;
      ++st.left;
      st.travel_times.push_back(now - m.start_time);
      if (skate) {  // its last measure, before it goes
        st.max_foot_skate = std::max(st.max_foot_skate, skate->max);
        st.skate_steps += skate->steps;
      }
      left.send({m.id, static_cast<std::uint16_t>(k), now, now - m.start_time});
      cmd->destroy(e);
      return;
    }
  });
}

// ---- crowd.measure -----------------------------------------------------------------

namespace {

struct Partial {
  std::uint64_t overlaps = 0, walls = 0;
  float max_overlap = 0, max_wall = 0;
};

// Each pair of bodies once: of two people here, by the first in query order; of
// one here and a ghost, by the process of the lower id (the ghost's own process
// sees the pair the other way round).
void measure_contacts(const MeasureScratch& sc, const CrowdScene& s, ecs::ThreadPool* pool, Partial& total) {
  const std::size_t n = sc.previous.size();  // people here; the ghosts follow them in position and radius
  float r_max = 0;
  for (float r : sc.radius) r_max = std::max(r_max, r);
  std::mutex mutex;
  auto run = [&](std::size_t b, std::size_t e) {
    Partial p;
    thread_local std::vector<std::uint32_t> edges;
    for (std::size_t i = b; i < e; ++i) {
      const glm::vec2 at = sc.position[i];
      const float ri = sc.radius[i];
      sc.grid.for_each_near(at, ri + r_max, [&](std::size_t j, float d2) {
        if (j < n ? j <= i : sc.id[j] < sc.id[i]) return;
        const float depth = ri + sc.radius[j] - std::sqrt(d2);
        if (depth > 0.01f) ++p.overlaps;
        p.max_overlap = std::max(p.max_overlap, depth);
      });
      s.obstacles.edges_near(at, ri, edges);
      float nearest = std::numeric_limits<float>::max();
      for (std::uint32_t k : edges) {
        const auto& ed = s.obstacles.edges()[k];
        nearest = std::min(nearest, distance_to_segment(ed.a, ed.b, at));
      }
      const float depth = ri - nearest;
      if (depth > 0.01f) ++p.walls;
      if (depth > 0) p.max_wall = std::max(p.max_wall, depth);
    }
    const std::lock_guard lock(mutex);
    total.overlaps += p.overlaps;
    total.walls += p.walls;
    total.max_overlap = std::max(total.max_overlap, p.max_overlap);
    total.max_wall = std::max(total.max_wall, p.max_wall);
  };
  if (pool)
    pool->parallel_for(n, 256, run);
  else
    run(0, n);
}

void sample(const MeasureScratch& sc, const FloorPlan& plan, double now, double interval, CrowdStats& st) {
  if (st.areas.size() != plan.areas.size()) st.areas.resize(plan.areas.size());
  const std::size_t n = sc.previous.size();  // the people here, not the ghosts
  for (std::size_t a = 0; a < plan.areas.size(); ++a) {
    const PlanPolygon& poly = plan.areas[a].polygon;
    AreaSample smp;
    smp.time = now;
    double speed = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (contains(poly, sc.position[i])) {
        ++smp.people;
        speed += length(sc.velocity[i]);
      }
    smp.density = static_cast<float>(smp.people) / std::max(area(poly), 1e-6f);
    smp.speed = smp.people ? static_cast<float>(speed / smp.people) : 0.0f;
    st.areas[a].push_back(smp);
  }
  st.inside.emplace_back(now, static_cast<std::uint32_t>(n));
  DensityMap& m = st.density;
  if (m.width == 0) {
    PlanBounds b;
    for (const PlanPolygon& f : plan.floor) b.add(f);
    const glm::vec2 lo = b.lo, hi = b.hi;
    m.origin = lo;
    m.width = std::max(1, static_cast<int>(std::ceil((hi.x - lo.x) / m.cell)));
    m.height = std::max(1, static_cast<int>(std::ceil((hi.y - lo.y) / m.cell)));
    m.person_seconds.assign(static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height), 0.0f);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec2 p = sc.position[i];
    const int x = static_cast<int>(std::floor((p.x - m.origin.x) / m.cell));
    const int z = static_cast<int>(std::floor((p.y - m.origin.y) / m.cell));
    if (x >= 0 && z >= 0 && x < m.width && z < m.height)
      m.person_seconds[static_cast<std::size_t>(z) * static_cast<std::size_t>(m.width) + static_cast<std::size_t>(x)] +=
          static_cast<float>(interval);
  }
  m.seconds += interval;
}

}  // namespace

void crowd_measure_system(ecs::Query<const CrowdMember, const CrowdMotion, ecs::Opt<const FootSkate>> people,
                          ecs::Res<const CrowdScene> scene, ecs::Res<CrowdStats> stats, ecs::Res<const ecs::Time> time,
                          ecs::OptRes<const CrowdGhosts> ghosts, ecs::Local<MeasureScratch> scratch) {
  MeasureScratch& sc = *scratch;
  const CrowdScene& s = *scene;
  const FloorPlan& plan = *s.plan;
  CrowdStats& st = *stats;
  sc.position.clear();
  sc.velocity.clear();
  sc.previous.clear();
  sc.radius.clear();
  sc.id.clear();
  float skate = 0;
  people.each([&](const CrowdMember& m, const CrowdMotion& mo, const FootSkate* fs) {
    if (fs) skate = std::max(skate, fs->max);
    if (m.phase == CrowdPhase::left) return;  // out, removed at the end of this tick
    sc.position.push_back(mo.position);
    sc.velocity.push_back(mo.velocity);
    sc.previous.push_back(mo.previous);
    sc.radius.push_back(m.radius);
    sc.id.push_back(m.id);
  });
  if (ghosts)
    for (const Ghost& g : ghosts->people) {
      sc.position.push_back(g.position);
      sc.radius.push_back(g.radius);
      sc.id.push_back(g.id);
    }
  sc.grid.build(sc.position, 1.0f);
  Partial p;
  measure_contacts(sc, s, people.pool(), p);
  st.overlaps_deeper_than_1cm += p.overlaps;
  st.max_overlap = std::max(st.max_overlap, p.max_overlap);
  st.inside_walls += p.walls;
  st.max_wall_depth = std::max(st.max_wall_depth, p.max_wall);
  st.max_foot_skate = std::max(st.max_foot_skate, skate);
  if (st.line_crossings.size() != plan.lines.size()) st.line_crossings.resize(plan.lines.size());
  for (std::size_t l = 0; l < plan.lines.size(); ++l)
    for (std::size_t i = 0; i < sc.previous.size(); ++i)
      if (sc.previous[i] != sc.position[i] && crosses(sc.previous[i], sc.position[i], plan.lines[l].a, plan.lines[l].b))
        ++st.line_crossings[l];
  const double now = time->sim_time + time->dt;
  if (now - st.last_sample >= s.settings.sample_interval - 1e-9) {
    if (st.density.width == 0) st.density.cell = s.settings.density_cell;
    sample(sc, plan, now, s.settings.sample_interval, st);
    st.last_sample = now;
  }
  ++st.ticks;
}

// ---- the plugin ----------------------------------------------------------------------

void CrowdPlugin::build(ecs::App& app) {
  using ecs::Stage;
  namespace sets = systems::sets;
  ecs::Scheduler& s = app.scheduler();
  systems::configure_pipeline(s);
  app.init_resource<CrowdStats>();
  app.add_event<PersonLeft>();
  app.add_event<PersonArrived>();
  const auto has_scene = ecs::conditions::resource_exists<CrowdScene>();
  s.add("crowd.events", Stage::FixedUpdate, crowd_events_system).in_set(sets::plan).run_if(has_scene);
  s.add("crowd.navigate", Stage::FixedUpdate, crowd_navigate_system)
      .in_set(sets::plan)
      .after("crowd.events")
      .run_if(has_scene);
  s.add("crowd.avoid", Stage::FixedUpdate, crowd_avoid_system).in_set(sets::steer).run_if(has_scene);
  s.add("crowd.realise", Stage::FixedUpdate, realise_velocity_system).in_set(sets::steer).after("crowd.avoid");
  s.add("crowd.points", Stage::FixedUpdate, point_mover_system).in_set(sets::locomotion);
  s.add("crowd.sense", Stage::FixedUpdate, crowd_sense_system).in_set(sets::measure);
  s.add("crowd.exits", Stage::FixedUpdate, crowd_exit_system).in_set(sets::record).run_if(has_scene);
  // A distributed crowd's halo exchange, after the people who left are known and
  // before the measurements, which count contacts with the ghosts.
  s.add("crowd.halo", Stage::FixedUpdate, crowd_halo_system)
      .in_set(sets::record)
      .after("crowd.exits")
      .run_if(ecs::conditions::resource_exists<HaloLink>());
  s.add("crowd.measure", Stage::FixedUpdate, crowd_measure_system)
      .in_set(sets::record)
      .after("crowd.exits")
      .after("crowd.halo")
      .run_if(has_scene);
}

}  // namespace simhuman::crowd
