// Floor plans: the 2-D geometry a crowd walks in (walkable floor, walls, obstacles,
// doors, exits) and what a crowd scene says about people (spawn regions, goals,
// measurement areas and lines, timed events such as a fire). A shared immutable
// asset: the scene reader fills it (io/scene.hpp), the navigation mesh is built from
// it (systems/crowd/navmesh.hpp) and the avoidance reads its blocking edges. What
// changes while a crowd runs (a door closed, the fire's reach) is kept elsewhere
// (systems/crowd), never here.
//
// Plan coordinates are floor coordinates: a glm::vec2 p is the world point
// (p.x, 0, p.y), metres, on the floor y = 0. Headings are radians about +Y, 0 = +Z.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

namespace simhuman {

/// A closed polygon on the floor: its vertices in order (either orientation unless
/// said otherwise), the last joined to the first; at least 3, simple.
using PlanPolygon = std::vector<glm::vec2>;

/// A wall: a polyline of at least 2 points, `thickness` wide (centred on the line).
struct PlanWall {
  std::string name;  ///< optional, for messages
  std::vector<glm::vec2> points;
  float thickness = 0.2f;  ///< m
};
/// A solid obstacle (a pillar, a table): nobody walks inside the polygon.
struct PlanObstacle {
  std::string name;
  PlanPolygon polygon;
};
/// A doorway inside the plan: the segment a..b across a gap in a wall. Open, people
/// pass through; closed (at the start or by an event), it blocks like a wall.
struct PlanDoor {
  std::string name;  ///< required, unique among doors and exits
  glm::vec2 a{0.0f}, b{0.0f};
  bool open = true;
  float width() const { return glm::distance(a, b); }
};
/// A way out: the segment a..b on the floor's edge (or across a gap in an outer
/// wall). A person who crosses it has left and is counted for it.
struct PlanExit {
  std::string name;  ///< required, unique among doors and exits
  glm::vec2 a{0.0f}, b{0.0f};
  bool open = true;
  float width() const { return glm::distance(a, b); }
};
/// Where people start.
struct PlanRegion {
  std::string name;  ///< required, unique among regions
  PlanPolygon polygon;
  int count = 0;      ///< people to place (exactly one of count and density is given)
  float density = 0;  ///< people per m² of the polygon's area (rounded to a count)
  /// Facing at the start, radians; none: towards the first step of the way to the goal.
  std::optional<float> heading;
  std::string goal;  ///< a PlanGoal's name; empty: the nearest open exit
  /// Pre-movement time, s: each person waits a time drawn uniformly from [min, max]
  /// before setting off (0, 0: everyone at once).
  float premovement_min = 0, premovement_max = 0;
  float female_share = 0.5f;  ///< 0..1, the fraction given a female body
  /// A free walking speed for everyone here, m/s (a test's fixed speed); none:
  /// drawn per person from the documented distribution (docs/crowds.md §3.1).
  std::optional<float> speed;
};
/// Where people go: through `waypoints` in order, then out by `exit` (an exit's
/// name, or empty for the nearest open exit), unless `stay` says they stop at the
/// last waypoint.
struct PlanGoal {
  std::string name;  ///< required, unique among goals
  std::vector<glm::vec2> waypoints;
  std::string exit;
  bool stay = false;    ///< stop at the last waypoint instead of leaving
  float radius = 0.5f;  ///< a waypoint counts as reached within this distance, m
};
/// A measuring area: density (people/m²) and mean speed (m/s) inside it over time.
struct PlanArea {
  std::string name;  ///< required, unique among areas
  PlanPolygon polygon;
};
/// A counting line: people crossing a..b (either way; flow per second and per metre).
struct PlanLine {
  std::string name;  ///< required, unique among lines
  glm::vec2 a{0.0f}, b{0.0f};
};
/// Something that happens at a set time.
struct PlanEvent {
  enum class Kind : std::uint8_t {
    fire,        ///< a fire starts at `position` with `radius`, growing by `spread` m/s up to `max_radius`
    close_door,  ///< the door or exit named `target` closes
    open_door,   ///< the door or exit named `target` opens
  };
  Kind kind = Kind::fire;
  double time = 0;     ///< s from the start
  std::string target;  ///< close_door / open_door: a door's or an exit's name
  glm::vec2 position{0.0f};
  float radius = 1.0f;      ///< m, fire only
  float spread = 0.0f;      ///< m/s, fire only
  float max_radius = 1.0f;  ///< m, fire only (≥ radius)
};

/// The floor plan of a crowd scene.
struct FloorPlan {
  /// The walkable floor: the union of these polygons. Empty: the scene's room
  /// rectangle (io/scene.hpp fills it in).
  std::vector<PlanPolygon> floor;
  std::vector<PlanWall> walls;
  std::vector<PlanObstacle> obstacles;
  std::vector<PlanDoor> doors;
  std::vector<PlanExit> exits;
  std::vector<PlanRegion> regions;
  std::vector<PlanGoal> goals;
  std::vector<PlanArea> areas;
  std::vector<PlanLine> lines;
  std::vector<PlanEvent> events;
};

// ---- Geometry used by every crowd system (inline: small and hot) ----

/// Signed area of a polygon, m²: positive counter-clockwise in the (x, z) plane
/// read with x to the right and z up.
inline float signed_area(std::span<const glm::vec2> p) {
  double a = 0;
  for (std::size_t i = 0, n = p.size(); i < n; ++i) {
    const glm::vec2 u = p[i], v = p[(i + 1) % n];
    a += static_cast<double>(u.x) * v.y - static_cast<double>(v.x) * u.y;
  }
  return static_cast<float>(0.5 * a);
}
inline float area(std::span<const glm::vec2> p) { return std::abs(signed_area(p)); }

/// The people a region places: its count, or (when it gives a density) the density
/// times the polygon's area, rounded to the nearest whole number.
inline int region_people(const PlanRegion& r) {
  if (r.density <= 0) return r.count;
  const double n = std::round(static_cast<double>(r.density) * area(r.polygon));
  return n >= 2147483647.0 ? 2147483647 : static_cast<int>(n);
}

/// The index of the element of `list` (doors, exits, goals, ...) called `name`, or −1.
template <class List>
int find_named(const List& list, std::string_view name) {
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].name == name) return static_cast<int>(i);
  return -1;
}

/// The axis-aligned box around points: lo, hi (floor m). Empty input: lo > hi.
struct PlanBounds {
  glm::vec2 lo{std::numeric_limits<float>::max()}, hi{std::numeric_limits<float>::lowest()};
  void add(std::span<const glm::vec2> points) {
    for (glm::vec2 p : points) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
  }
};
inline PlanBounds bounds(std::span<const glm::vec2> points) {
  PlanBounds b;
  b.add(points);
  return b;
}

/// Whether `q` is inside the polygon (even-odd rule; a point on an edge may go either way).
inline bool contains(std::span<const glm::vec2> p, glm::vec2 q) {
  bool in = false;
  for (std::size_t i = 0, n = p.size(), j = n - 1; i < n; j = i++) {
    const glm::vec2 a = p[i], b = p[j];
    if ((a.y > q.y) != (b.y > q.y) && q.x < (b.x - a.x) * (q.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

/// The point of segment a..b nearest to q.
inline glm::vec2 closest_on_segment(glm::vec2 a, glm::vec2 b, glm::vec2 q) {
  const glm::vec2 d = b - a;
  const float len2 = glm::dot(d, d);
  const float t = len2 > 0 ? glm::clamp(glm::dot(q - a, d) / len2, 0.0f, 1.0f) : 0.0f;
  return a + t * d;
}
inline float distance_to_segment(glm::vec2 a, glm::vec2 b, glm::vec2 q) {
  return glm::distance(q, closest_on_segment(a, b, q));
}

/// The rectangle a wall segment a..b of `thickness` covers, counter-clockwise. A
/// degenerate segment gives a square of side `thickness` around a.
inline PlanPolygon thick_segment(glm::vec2 a, glm::vec2 b, float thickness) {
  glm::vec2 d = b - a;
  const float len = glm::length(d);
  d = len > 1e-6f ? d / len : glm::vec2(1.0f, 0.0f);
  const glm::vec2 n(-d.y, d.x);
  const float h = 0.5f * thickness;
  if (len <= 1e-6f) b = a;
  // Extend along the segment by half the thickness so consecutive segments of a
  // polyline overlap at their corners (no gap at a bend).
  const glm::vec2 a0 = a - h * d, b0 = b + h * d;
  PlanPolygon r{a0 - h * n, b0 - h * n, b0 + h * n, a0 + h * n};
  if (signed_area(r) < 0) std::swap(r[1], r[3]);
  return r;
}

/// Every solid polygon of the plan, counter-clockwise: each wall segment as a
/// rectangle, each obstacle, and each door or exit that `closed` says is closed
/// (closed(kind, index) with kind 0 = door, 1 = exit) as a rectangle of the wall
/// thickness `door_thickness` across its segment. The floor's own edge is not here:
/// see FloorPlan::floor.
template <class Closed>
std::vector<PlanPolygon> solid_polygons(const FloorPlan& plan, Closed&& closed, float door_thickness = 0.2f) {
  std::vector<PlanPolygon> out;
  for (const PlanWall& w : plan.walls)
    for (std::size_t i = 0; i + 1 < w.points.size(); ++i)
      out.push_back(thick_segment(w.points[i], w.points[i + 1], w.thickness));
  for (const PlanObstacle& o : plan.obstacles) {
    PlanPolygon p = o.polygon;
    if (signed_area(p) < 0) p.assign(o.polygon.rbegin(), o.polygon.rend());
    out.push_back(std::move(p));
  }
  for (std::size_t i = 0; i < plan.doors.size(); ++i)
    if (closed(0, i)) out.push_back(thick_segment(plan.doors[i].a, plan.doors[i].b, door_thickness));
  for (std::size_t i = 0; i < plan.exits.size(); ++i)
    if (closed(1, i)) out.push_back(thick_segment(plan.exits[i].a, plan.exits[i].b, door_thickness));
  return out;
}
/// solid_polygons with the doors and exits as the plan gives them (open or not).
inline std::vector<PlanPolygon> solid_polygons(const FloorPlan& plan) {
  return solid_polygons(plan,
                        [&](int kind, std::size_t i) { return kind == 0 ? !plan.doors[i].open : !plan.exits[i].open; });
}

}  // namespace simhuman
