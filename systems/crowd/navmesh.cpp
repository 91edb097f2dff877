// The navigation mesh (navmesh.hpp): Recast rasterises the plan's floor once into a
// compact heightfield (cells outside the floor and under walls and obstacles marked
// unwalkable); every (re)build restores those cells, marks the closed doors and
// exits and the blocked circles unwalkable, shrinks the walkable cells by the agent
// radius and runs Recast's regions, contours and polygon mesh into one Detour tile.
// Paths: the exact shortest path over those polygons (any_angle.hpp); snapping to
// the mesh and straight-line tests: Detour.
#include "systems/crowd/navmesh.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>
#include <string>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "systems/crowd/any_angle.hpp"

#include "DetourNavMesh.h"
#include "DetourNavMeshBuilder.h"
#include "DetourNavMeshQuery.h"
#include "Recast.h"

namespace simhuman::crowd {

namespace {

// Recast's cells are cell_size wide and this high. The floor is flat (y = 0), so the
// height only bounds the heightfield: 2 m of headroom over a floor between −1 and 3 m.
constexpr float kCellHeight = 0.1f;
constexpr float kFloorMinY = -1.0f, kFloorMaxY = 3.0f;
constexpr float kHeadroom = 2.0f;  // m, Recast's walkable height (nothing hangs over a plan's floor)
constexpr float kClimb = 0.2f;     // m, a step; unused on a flat floor but Detour wants one
constexpr int kPadCells = 2;       // unwalkable cells around the floor's bounds
constexpr unsigned short kWalkFlag = 1;
// The most nodes one shortest-path search may make (about 60 bytes each) before it
// gives up for Detour's A*; a 30 m × 20 m office needs a few hundred.
constexpr std::size_t kMaxSearchNodes = 1u << 18;

template <class T, void (*F)(T*)>
struct Freer {
  void operator()(T* p) const { F(p); }
};
using HeightfieldPtr = std::unique_ptr<rcHeightfield, Freer<rcHeightfield, rcFreeHeightField>>;
using CompactPtr = std::unique_ptr<rcCompactHeightfield, Freer<rcCompactHeightfield, rcFreeCompactHeightfield>>;
using ContoursPtr = std::unique_ptr<rcContourSet, Freer<rcContourSet, rcFreeContourSet>>;
using PolyMeshPtr = std::unique_ptr<rcPolyMesh, Freer<rcPolyMesh, rcFreePolyMesh>>;
using DetourPtr = std::unique_ptr<dtNavMesh, Freer<dtNavMesh, dtFreeNavMesh>>;
using QueryPtr = std::unique_ptr<dtNavMeshQuery, Freer<dtNavMeshQuery, dtFreeNavMeshQuery>>;

// Keeps Recast's warnings and errors so a failure can say what went wrong.
class BuildContext final : public rcContext {
 public:
  BuildContext() : rcContext(true) { enableTimer(false); }
  std::string messages;

 protected:
  void doLog(const rcLogCategory category, const char* msg, const int len) override {
    if (category == RC_LOG_PROGRESS) return;
    if (!messages.empty()) messages += "; ";
    messages.append(msg, static_cast<std::size_t>(std::max(len, 0)));
  }
};

[[noreturn]] void fail(const BuildContext& ctx, const std::string& what) {
  throw NavMeshError("NavMesh: " + what + (ctx.messages.empty() ? "" : " (Recast: " + ctx.messages + ")"));
}

double turn(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
  const glm::dvec2 u = b - a, v = c - b;
  return u.x * v.y - u.y * v.x;
}

// Ear clipping of a simple polygon (either orientation): counter-clockwise triangles
// of vertex indices. Vertices where the outline runs straight on are dropped. None
// when no ear is left (the polygon crosses itself).
std::optional<std::vector<std::array<int, 3>>> triangulate(std::span<const glm::vec2> poly) {
  const int n = static_cast<int>(poly.size());
  std::vector<int> v(static_cast<std::size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  if (signed_area(poly) < 0) std::reverse(v.begin(), v.end());
  auto p = [&](int i) { return glm::dvec2(poly[static_cast<std::size_t>(i)]); };
  constexpr double eps = 1e-12;  // m², twice a triangle's area below which it is a line
  auto inside = [&](int a, int b, int c, int q) {
    return turn(p(a), p(b), p(q)) >= 0 && turn(p(b), p(c), p(q)) >= 0 && turn(p(c), p(a), p(q)) >= 0;
  };
  std::vector<std::array<int, 3>> tris;
  while (v.size() > 3) {
    const std::size_t m = v.size();
    std::optional<std::size_t> ear, straight;
    for (std::size_t i = 0; i < m && !ear; ++i) {
      const int a = v[(i + m - 1) % m], b = v[i], c = v[(i + 1) % m];
      const double t = turn(p(a), p(b), p(c));
      if (std::abs(t) <= eps && !straight) straight = i;
      if (t <= eps) continue;
      const bool empty = std::none_of(v.begin(), v.end(), [&](int q) {
        return q != a && q != b && q != c && p(q) != p(a) && p(q) != p(b) && p(q) != p(c) && inside(a, b, c, q);
      });
      if (empty) ear = i;
    }
    if (ear) tris.push_back({v[(*ear + m - 1) % m], v[*ear], v[(*ear + 1) % m]});
    const std::optional<std::size_t> drop = ear ? ear : straight;
    if (!drop) return std::nullopt;
    v.erase(v.begin() + static_cast<std::ptrdiff_t>(*drop));
  }
  if (v.size() == 3 && turn(p(v[0]), p(v[1]), p(v[2])) > eps) tris.push_back({v[0], v[1], v[2]});
  return tris;
}

std::vector<float> to_recast(std::span<const glm::vec2> poly) {
  std::vector<float> out;
  out.reserve(poly.size() * 3);
  for (const glm::vec2 p : poly) out.insert(out.end(), {p.x, 0.0f, p.y});
  return out;
}

// Whether segments p0..p1 and q0..q1 meet (touching counts).
bool segments_meet(glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 q0, glm::dvec2 q1) {
  const double d1 = turn(q0, q1, p0), d2 = turn(q0, q1, p1), d3 = turn(p0, p1, q0), d4 = turn(p0, p1, q1);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](glm::dvec2 a, glm::dvec2 b, glm::dvec2 q, double t) {
    return t == 0 && std::min(a.x, b.x) <= q.x && q.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= q.y &&
           q.y <= std::max(a.y, b.y);
  };
  return on(q0, q1, p0, d1) || on(q0, q1, p1, d2) || on(p0, p1, q0, d3) || on(p0, p1, q1, d4);
}

// A simple polygon: at least 3 vertices, no two edges meet except neighbours at
// their shared vertex. O(n²), for plan-sized polygons.
bool is_simple(std::span<const glm::vec2> poly) {
  const std::size_t n = poly.size();
  if (n < 3) return false;
  auto p = [&](std::size_t i) { return glm::dvec2(poly[i % n]); };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // neighbours share a vertex
      if (segments_meet(p(i), p(i + 1), p(j), p(j + 1))) return false;
    }
  return true;
}

// The convex hull, counter-clockwise (Andrew's monotone chain).
std::vector<glm::vec2> convex_hull(std::vector<glm::vec2> pts) {
  std::sort(pts.begin(), pts.end(), [](glm::vec2 a, glm::vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  std::vector<glm::vec2> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && turn(glm::dvec2(h[k - 2]), glm::dvec2(h[k - 1]), glm::dvec2(pts[i])) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && turn(glm::dvec2(h[k - 2]), glm::dvec2(h[k - 1]), glm::dvec2(pts[i])) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k > 1 ? k - 1 : k);
  return h;
}

// Marks the cells whose centre lies in a convex polygon (either orientation).
void mark_centres(BuildContext& ctx, rcCompactHeightfield& chf, std::span<const glm::vec2> poly, unsigned char area) {
  const std::vector<float> v = to_recast(poly);
  rcMarkConvexPolyArea(&ctx, v.data(), static_cast<int>(poly.size()), kFloorMinY, kFloorMaxY, area, chf);
}

// Marks every cell a convex polygon overlaps (not just those whose centre it
// covers): a solid thinner than a cell, or a sharp tip, still blocks, and the
// clearance from a solid is never less than the shrinking. Those are the cells
// whose centre lies in the polygon grown by the cell's square (a hair less, so a
// cell that only touches the polygon along an edge stays walkable).
void mark_overlap(BuildContext& ctx, rcCompactHeightfield& chf, std::span<const glm::vec2> poly, unsigned char area) {
  const float h = 0.5f * chf.cs * (1.0f - 1e-3f);
  std::vector<glm::vec2> grown;
  for (const glm::vec2 v : poly)
    for (const glm::vec2 d : {glm::vec2(-h, -h), glm::vec2(h, -h), glm::vec2(h, h), glm::vec2(-h, h)})
      grown.push_back(v + d);
  mark_centres(ctx, chf, convex_hull(std::move(grown)), area);
}

// Marks every cell a simple polygon (convex or not) overlaps, through its triangles.
void mark_polygon(BuildContext& ctx, rcCompactHeightfield& chf, std::span<const glm::vec2> poly, unsigned char area,
                  const std::string& what) {
  const auto tris = is_simple(poly) ? triangulate(poly) : std::nullopt;
  if (!tris) fail(ctx, what + " is not a simple polygon");
  for (const auto& t : *tris) {
    const std::array<glm::vec2, 3> tri{poly[static_cast<std::size_t>(t[0])], poly[static_cast<std::size_t>(t[1])],
                                       poly[static_cast<std::size_t>(t[2])]};
    mark_overlap(ctx, chf, tri, area);
  }
}

// Marks every cell a disc overlaps.
void mark_disc(rcCompactHeightfield& chf, glm::vec2 centre, float radius, unsigned char area) {
  const float cs = chf.cs, h = 0.5f * cs;
  auto cell = [&](float v, float origin, int n) {
    return std::clamp(static_cast<int>(std::floor((v - origin) / cs)), 0, n - 1);
  };
  const int x0 = cell(centre.x - radius, chf.bmin[0], chf.width), x1 = cell(centre.x + radius, chf.bmin[0], chf.width);
  const int z0 = cell(centre.y - radius, chf.bmin[2], chf.height),
            z1 = cell(centre.y + radius, chf.bmin[2], chf.height);
  for (int z = z0; z <= z1; ++z)
    for (int x = x0; x <= x1; ++x) {
      // The distance from the centre to the cell's square.
      const float dx = std::max(std::abs(chf.bmin[0] + (static_cast<float>(x) + 0.5f) * cs - centre.x) - h, 0.0f);
      const float dz = std::max(std::abs(chf.bmin[2] + (static_cast<float>(z) + 0.5f) * cs - centre.y) - h, 0.0f);
      if (dx * dx + dz * dz >= radius * radius) continue;
      const rcCompactCell& c = chf.cells[x + z * chf.width];
      for (unsigned i = c.index, end = c.index + c.count; i < end; ++i)
        if (chf.areas[i] != RC_NULL_AREA) chf.areas[i] = area;
    }
}

// Rasterisation covers every cell a floor triangle touches, so the floor would
// reach up to a cell past its edge. This keeps only the cells whose centre lies in
// a floor polygon, so the floor's edge lands within half a cell of its place (a
// solid, by contrast, takes every cell it touches). Scanline per row of centres.
void keep_floor_cells(rcCompactHeightfield& chf, const std::vector<PlanPolygon>& floor) {
  const auto w = static_cast<std::size_t>(chf.width);
  std::vector<unsigned char> in(w);
  std::vector<float> xs;
  for (int z = 0; z < chf.height; ++z) {
    const float zc = chf.bmin[2] + (static_cast<float>(z) + 0.5f) * chf.cs;
    std::fill(in.begin(), in.end(), 0);
    for (const PlanPolygon& poly : floor) {
      xs.clear();
      for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
        const glm::vec2 a = poly[i], b = poly[(i + 1) % n];
        if ((a.y > zc) != (b.y > zc)) xs.push_back(a.x + (zc - a.y) * (b.x - a.x) / (b.y - a.y));
      }
      std::sort(xs.begin(), xs.end());
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
        // The cells whose centre x is in [xs[k], xs[k+1]) (Recast's even-odd rule).
        auto first = [&](float x) {
          const float c = std::ceil((x - chf.bmin[0]) / chf.cs - 0.5f);
          return static_cast<std::size_t>(std::clamp(c, 0.0f, static_cast<float>(w)));
        };
        std::fill(in.begin() + static_cast<std::ptrdiff_t>(first(xs[k])),
                  in.begin() + static_cast<std::ptrdiff_t>(first(xs[k + 1])), 1);
      }
    }
    for (std::size_t x = 0; x < w; ++x) {
      if (in[x]) continue;
      const rcCompactCell& c = chf.cells[x + static_cast<std::size_t>(z) * w];
      for (unsigned i = c.index, end = c.index + c.count; i < end; ++i) chf.areas[i] = RC_NULL_AREA;
    }
  }
}

// Where segment a..b meets segment c..d, as a fraction of a..b; none if apart.
std::optional<double> crossing(glm::vec2 a, glm::vec2 b, glm::vec2 c, glm::vec2 d) {
  const glm::dvec2 p(a), r = glm::dvec2(b) - p, q(c), s = glm::dvec2(d) - q;
  const double den = r.x * s.y - r.y * s.x;
  if (std::abs(den) < 1e-12) return std::nullopt;  // parallel: walking along a doorway is not through it
  const glm::dvec2 w = q - p;
  const double t = (w.x * s.y - w.y * s.x) / den, u = (w.x * r.y - w.y * r.x) / den;
  if (t < 0 || t > 1 || u < 0 || u > 1) return std::nullopt;
  return t;
}

}  // namespace

namespace detail {

// One built mesh, immutable once published: queries on any thread read it.
struct NavSnapshot {
  std::uint64_t version = 0;
  DetourPtr mesh;     // null: nothing is walkable
  SearchMesh search;  // the same polygons, in Detour's order
  std::vector<bool> exits_open;
  int polygons = 0, vertices = 0;
};

// What a NavMesh shares with its NavQuery objects.
struct NavShared {
  NavMeshSettings settings;
  std::vector<PlanDoor> doors;
  std::vector<PlanExit> exits;
  std::atomic<std::uint64_t> version{0};
  mutable std::mutex mutex;
  std::shared_ptr<const NavSnapshot> current;  // guarded by mutex

  std::shared_ptr<const NavSnapshot> get() const {
    const std::lock_guard lock(mutex);
    return current;
  }
  void publish(std::shared_ptr<const NavSnapshot> s) {
    const std::lock_guard lock(mutex);
    const std::uint64_t v = s->version;
    current = std::move(s);
    version.store(v, std::memory_order_release);
  }
};

}  // namespace detail

using detail::NavShared;
using detail::NavSnapshot;
using detail::SearchMesh;

struct NavMesh::Impl {
  std::shared_ptr<NavShared> shared;
  CompactPtr chf;
  std::vector<unsigned char> base_areas;  // after the floor, walls and obstacles
  int erode_cells = 0, min_region = 0, merge_region = 0, max_edge_cells = 0;
  float max_error_cells = 0;
  NavState state;
  NavMeshStats stats;

  void rasterise(const FloorPlan& plan, BuildContext& ctx);
  void mark_state(BuildContext& ctx, const NavState& s);
  std::shared_ptr<NavSnapshot> build(const NavState& s, std::uint64_t version);
  void make_detour(BuildContext& ctx, rcPolyMesh& pmesh, NavSnapshot& out) const;
  bool apply(NavState s);
  bool set_open(const std::string& kind, std::size_t i, bool open);
};

namespace {

void check_settings(const NavMeshSettings& s) {
  auto positive = [](float v) { return std::isfinite(v) && v > 0; };
  auto at_least_zero = [](float v) { return std::isfinite(v) && v >= 0; };
  std::string bad;
  if (!at_least_zero(s.agent_radius))
    bad = "agent_radius must be finite and >= 0";
  else if (!positive(s.cell_size))
    bad = "cell_size must be finite and > 0";
  else if (s.max_vertices_per_polygon < 3 || s.max_vertices_per_polygon > DT_VERTS_PER_POLYGON)
    bad = "max_vertices_per_polygon must be 3.." + std::to_string(DT_VERTS_PER_POLYGON);
  else if (!at_least_zero(s.max_edge_length) || !at_least_zero(s.max_simplification_error) ||
           !at_least_zero(s.min_island_area) || !at_least_zero(s.merge_region_area))
    bad = "max_edge_length, max_simplification_error, min_island_area and merge_region_area must be finite and >= 0";
  else if (!positive(s.door_thickness) || !positive(s.search_distance))
    bad = "door_thickness and search_distance must be finite and > 0";
  else if (s.max_search_nodes < 1 || s.max_search_nodes > 65535)
    bad = "max_search_nodes must be 1..65535";
  if (!bad.empty()) throw NavMeshError("NavMesh settings: " + bad);
}

}  // namespace

void NavMesh::Impl::rasterise(const FloorPlan& plan, BuildContext& ctx) {
  const NavMeshSettings& s = shared->settings;
  const float cs = s.cell_size;
  glm::vec2 lo(FLT_MAX), hi(-FLT_MAX);
  double floor_area = 0;
  for (const PlanPolygon& poly : plan.floor) {
    floor_area += area(poly);
    for (const glm::vec2 p : poly) lo = glm::min(lo, p), hi = glm::max(hi, p);
  }
  if (plan.floor.empty() || !(floor_area > 0)) fail(ctx, "the plan has no walkable floor (FloorPlan::floor is empty)");
  if (!std::isfinite(lo.x + lo.y + hi.x + hi.y)) fail(ctx, "the floor has a coordinate that is not finite");
  // The grid is aligned to multiples of the cell size so that plan coordinates on
  // that grid (walls at round numbers) fall on cell edges, never on centres.
  const float bmin[3] = {(std::floor(lo.x / cs) - kPadCells) * cs, kFloorMinY,
                         (std::floor(lo.y / cs) - kPadCells) * cs};
  const double w = std::ceil(hi.x / cs) - std::floor(lo.x / cs) + 2 * kPadCells;
  const double h = std::ceil(hi.y / cs) - std::floor(lo.y / cs) + 2 * kPadCells;
  if (w >= 65535 || h >= 65535 || w * h > 1e8)
    fail(ctx, "the floor is " + std::to_string(static_cast<long long>(w)) + " × " +
                  std::to_string(static_cast<long long>(h)) +
                  " cells, more than one Detour tile holds (65535 a side, 1e8 in all): use a larger cell_size");
  const int wi = static_cast<int>(w), hi_cells = static_cast<int>(h);
  const float bmax[3] = {bmin[0] + static_cast<float>(wi) * cs, kFloorMaxY,
                         bmin[2] + static_cast<float>(hi_cells) * cs};
  stats.grid_width = wi;
  stats.grid_height = hi_cells;

  // The floor's triangles, walkable.
  std::vector<float> verts;
  std::vector<int> tris;
  for (std::size_t f = 0; f < plan.floor.size(); ++f) {
    const PlanPolygon& poly = plan.floor[f];
    const auto t = is_simple(poly) ? triangulate(poly) : std::nullopt;
    if (!t) fail(ctx, "floor polygon " + std::to_string(f) + " is not a simple polygon");
    const int base = static_cast<int>(verts.size() / 3);
    const std::vector<float> v = to_recast(poly);
    verts.insert(verts.end(), v.begin(), v.end());
    for (const auto& tri : *t) tris.insert(tris.end(), {base + tri[0], base + tri[1], base + tri[2]});
  }
  const std::vector<unsigned char> areas(tris.size() / 3, RC_WALKABLE_AREA);
  HeightfieldPtr hf(rcAllocHeightfield());
  if (!hf || !rcCreateHeightfield(&ctx, *hf, wi, hi_cells, bmin, bmax, cs, kCellHeight))
    fail(ctx, "could not create the heightfield");
  if (!rcRasterizeTriangles(&ctx, verts.data(), static_cast<int>(verts.size() / 3), tris.data(), areas.data(),
                            static_cast<int>(areas.size()), *hf, 1))
    fail(ctx, "could not rasterise the floor");
  chf.reset(rcAllocCompactHeightfield());
  const int headroom = static_cast<int>(std::ceil(kHeadroom / kCellHeight));
  const int climb = static_cast<int>(std::floor(kClimb / kCellHeight));
  if (!chf || !rcBuildCompactHeightfield(&ctx, headroom, climb, *hf, *chf))
    fail(ctx, "could not build the compact heightfield");

  // Outside the floor, walls and obstacles: never walkable.
  keep_floor_cells(*chf, plan.floor);
  for (const PlanWall& wall : plan.walls)
    for (std::size_t i = 0; i + 1 < wall.points.size(); ++i)
      mark_overlap(ctx, *chf, thick_segment(wall.points[i], wall.points[i + 1], wall.thickness), RC_NULL_AREA);
  for (std::size_t i = 0; i < plan.obstacles.size(); ++i) {
    const PlanObstacle& o = plan.obstacles[i];
    if (o.polygon.size() >= 3)
      mark_polygon(ctx, *chf, o.polygon, RC_NULL_AREA,
                   "obstacle " + std::to_string(i) + (o.name.empty() ? "" : " '" + o.name + "'"));
  }
  base_areas.assign(chf->areas, chf->areas + chf->spanCount);
}

// The parts of a build that change: closed doorways and blocked circles become
// unwalkable.
void NavMesh::Impl::mark_state(BuildContext& ctx, const NavState& s) {
  const NavMeshSettings& set = shared->settings;
  const std::size_t nd = shared->doors.size(), ne = shared->exits.size();
  auto segment = [&](std::size_t k) {
    return k < nd ? std::pair(shared->doors[k].a, shared->doors[k].b)
                  : std::pair(shared->exits[k - nd].a, shared->exits[k - nd].b);
  };
  auto open = [&](std::size_t k) { return k < nd ? s.doors_open[k] : s.exits_open[k - nd]; };
  auto block = [&](std::size_t k) { return thick_segment(segment(k).first, segment(k).second, set.door_thickness); };
  for (std::size_t k = 0; k < nd + ne; ++k)
    if (!open(k)) mark_overlap(ctx, *chf, block(k), RC_NULL_AREA);
  for (const BlockedCircle& c : s.blocked)
    if (c.radius > 0 && std::isfinite(c.radius + c.centre.x + c.centre.y))
      mark_disc(*chf, c.centre, c.radius, RC_NULL_AREA);
}

void NavMesh::Impl::make_detour(BuildContext& ctx, rcPolyMesh& pmesh, NavSnapshot& out) const {
  const NavMeshSettings& s = shared->settings;
  for (int i = 0; i < pmesh.npolys; ++i) pmesh.flags[i] = kWalkFlag;
  dtNavMeshCreateParams p;
  std::memset(&p, 0, sizeof(p));
  p.verts = pmesh.verts;
  p.vertCount = pmesh.nverts;
  p.polys = pmesh.polys;
  p.polyAreas = pmesh.areas;
  p.polyFlags = pmesh.flags;
  p.polyCount = pmesh.npolys;
  p.nvp = pmesh.nvp;
  p.walkableHeight = kHeadroom;
  p.walkableRadius = s.agent_radius;
  p.walkableClimb = kClimb;
  std::copy(pmesh.bmin, pmesh.bmin + 3, p.bmin);
  std::copy(pmesh.bmax, pmesh.bmax + 3, p.bmax);
  p.cs = pmesh.cs;
  p.ch = pmesh.ch;
  p.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  if (!dtCreateNavMeshData(&p, &data, &size))
    fail(ctx, "Detour could not make its mesh of " + std::to_string(pmesh.npolys) + " polygons and " +
                  std::to_string(pmesh.nverts) + " vertices (at most 65535 vertices)");
  out.mesh.reset(dtAllocNavMesh());
  if (!out.mesh || dtStatusFailed(out.mesh->init(data, size, DT_TILE_FREE_DATA))) {
    dtFree(data);
    fail(ctx, "Detour could not load its mesh");
  }

  // The search's copy, in world coordinates.
  SearchMesh& m = out.search;
  for (int v = 0; v < pmesh.nverts; ++v)
    m.verts.emplace_back(static_cast<double>(pmesh.bmin[0]) +
                             pmesh.verts[static_cast<std::size_t>(v) * 3] * static_cast<double>(pmesh.cs),
                         static_cast<double>(pmesh.bmin[2]) +
                             pmesh.verts[static_cast<std::size_t>(v) * 3 + 2] * static_cast<double>(pmesh.cs));
  std::vector<std::int32_t> vs, ns;
  for (int i = 0; i < pmesh.npolys; ++i) {
    const unsigned short* poly = &pmesh.polys[static_cast<std::size_t>(i) * 2 * static_cast<std::size_t>(pmesh.nvp)];
    vs.clear();
    ns.clear();
    for (int j = 0; j < pmesh.nvp && poly[j] != RC_MESH_NULL_IDX; ++j) {
      vs.push_back(poly[j]);
      const unsigned short nei = poly[pmesh.nvp + j];
      ns.push_back(nei == RC_MESH_NULL_IDX || (nei & 0x8000) ? -1 : nei);  // 0x8000: a tile border (none here)
    }
    m.add_polygon(vs, ns);
  }
  m.finish();
}

std::shared_ptr<NavSnapshot> NavMesh::Impl::build(const NavState& s, std::uint64_t version) {
  const auto t0 = std::chrono::steady_clock::now();
  BuildContext ctx;
  std::copy(base_areas.begin(), base_areas.end(), chf->areas);
  mark_state(ctx, s);
  if (!rcErodeWalkableArea(&ctx, erode_cells, *chf)) fail(ctx, "could not shrink the walkable area by the radius");
  // Monotone regions, not watershed: a third of the rebuild time (no distance
  // field), and their long thin polygons cost the paths nothing: the search is
  // exact over whatever polygons it gets (Detour's A* is not, either way).
  if (!rcBuildRegionsMonotone(&ctx, *chf, 0, min_region, merge_region)) fail(ctx, "could not build the regions");
  ContoursPtr cset(rcAllocContourSet());
  if (!cset || !rcBuildContours(&ctx, *chf, max_error_cells, max_edge_cells, *cset, RC_CONTOUR_TESS_WALL_EDGES))
    fail(ctx, "could not build the contours");
  PolyMeshPtr pmesh(rcAllocPolyMesh());
  if (!pmesh || !rcBuildPolyMesh(&ctx, *cset, shared->settings.max_vertices_per_polygon, *pmesh))
    fail(ctx, "could not build the polygon mesh");
  auto out = std::make_shared<NavSnapshot>();
  out->version = version;
  out->exits_open = s.exits_open;
  // No detail mesh: the floor is flat, and without one Detour triangulates each
  // polygon itself, which is all a detail mesh without height samples would be
  // (Recast 1.5.1's detail builder never returned with sample distance 0 here, and
  // with samples it took up to 9 ms for nothing).
  if (pmesh->npolys > 0) {
    make_detour(ctx, *pmesh, *out);
    out->polygons = pmesh->npolys;
    out->vertices = pmesh->nverts;
  }
  stats.polygons = out->polygons;
  stats.vertices = out->vertices;
  stats.last_build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// Opens or closes door or exit `i` (`kind` "door" or "exit").
bool NavMesh::Impl::set_open(const std::string& kind, std::size_t i, bool open) {
  std::vector<bool>& list = kind == "door" ? state.doors_open : state.exits_open;
  if (i >= list.size())
    throw NavMeshError("NavMesh::set_" + kind + "_open: " + kind + " " + std::to_string(i) + " out of range (" +
                       std::to_string(list.size()) + " " + kind + "s)");
  NavState s = state;
  (kind == "door" ? s.doors_open : s.exits_open)[i] = open;
  return apply(std::move(s));
}

bool NavMesh::Impl::apply(NavState s) {
  if (s.doors_open.size() != shared->doors.size() || s.exits_open.size() != shared->exits.size())
    throw NavMeshError("NavMesh::set_state: " + std::to_string(s.doors_open.size()) + " doors and " +
                       std::to_string(s.exits_open.size()) + " exits given, the plan has " +
                       std::to_string(shared->doors.size()) + " and " + std::to_string(shared->exits.size()));
  if (s == state) return false;
  shared->publish(build(s, shared->version.load(std::memory_order_relaxed) + 1));
  state = std::move(s);
  return true;
}

NavMesh::NavMesh(const FloorPlan& plan, const NavMeshSettings& settings) : impl_(std::make_unique<Impl>()) {
  const auto t0 = std::chrono::steady_clock::now();
  check_settings(settings);
  Impl& m = *impl_;
  m.shared = std::make_shared<NavShared>();
  m.shared->settings = settings;
  m.shared->doors = plan.doors;
  m.shared->exits = plan.exits;
  const float cs = settings.cell_size;
  // ceil(radius / cell), forgiving float error: 0.25 / 0.05 is 5 cells, not 6.
  m.erode_cells = static_cast<int>(std::ceil(settings.agent_radius / cs - 1e-3f));
  m.min_region = static_cast<int>(std::lround(settings.min_island_area / (cs * cs)));
  m.merge_region = static_cast<int>(std::lround(settings.merge_region_area / (cs * cs)));
  m.max_edge_cells = static_cast<int>(settings.max_edge_length / cs);
  m.max_error_cells = settings.max_simplification_error / cs;
  BuildContext ctx;
  m.rasterise(plan, ctx);
  for (const PlanDoor& d : plan.doors) m.state.doors_open.push_back(d.open);
  for (const PlanExit& e : plan.exits) m.state.exits_open.push_back(e.open);
  m.shared->publish(m.build(m.state, 1));
  if (m.stats.polygons == 0)
    fail(ctx, "nothing is walkable: the floor minus walls, obstacles and closed doors leaves no place " +
                  std::to_string(settings.agent_radius) + " m from them all");
  m.stats.first_build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

NavMesh::~NavMesh() = default;
NavMesh::NavMesh(NavMesh&&) noexcept = default;
NavMesh& NavMesh::operator=(NavMesh&&) noexcept = default;

const NavMeshSettings& NavMesh::settings() const { return impl_->shared->settings; }
std::uint64_t NavMesh::version() const { return impl_->shared->version.load(std::memory_order_acquire); }
const NavState& NavMesh::state() const { return impl_->state; }
NavMeshStats NavMesh::stats() const { return impl_->stats; }
std::size_t NavMesh::door_count() const { return impl_->shared->doors.size(); }
std::size_t NavMesh::exit_count() const { return impl_->shared->exits.size(); }

const PlanExit& NavMesh::exit(std::size_t i) const {
  if (i >= exit_count())
    throw NavMeshError("NavMesh::exit: exit " + std::to_string(i) + " out of range (" + std::to_string(exit_count()) +
                       " exits)");
  return impl_->shared->exits[i];
}

std::vector<PlanPolygon> NavMesh::polygons() const {
  const std::shared_ptr<const NavSnapshot> snap = impl_->shared->get();
  const SearchMesh& m = snap->search;
  std::vector<PlanPolygon> out(static_cast<std::size_t>(m.polygons()));
  for (int p = 0; p < m.polygons(); ++p)
    for (int k = m.first[p]; k < m.first[p + 1]; ++k) out[static_cast<std::size_t>(p)].emplace_back(m.verts[m.vert[k]]);
  return out;
}

bool NavMesh::set_door_open(std::size_t door, bool open) { return impl_->set_open("door", door, open); }
bool NavMesh::set_exit_open(std::size_t exit, bool open) { return impl_->set_open("exit", exit, open); }

bool NavMesh::set_blocked_circles(std::span<const BlockedCircle> circles) {
  NavState s = impl_->state;
  s.blocked.assign(circles.begin(), circles.end());
  return impl_->apply(std::move(s));
}

bool NavMesh::set_state(NavState state) { return impl_->apply(std::move(state)); }

// ---- Queries ----

// A point on the mesh: Detour's (x, y, z) and its polygon.
struct MeshPoint {
  dtPolyRef ref = 0;
  std::array<float, 3> pos{};
  glm::vec2 floor() const { return {pos[0], pos[2]}; }
};

struct NavQuery::Impl {
  std::shared_ptr<const NavShared> shared;
  std::shared_ptr<const NavSnapshot> snap;
  QueryPtr query{dtAllocNavMeshQuery()};
  dtQueryFilter filter;
  detail::PathSearch search;
  std::vector<dtPolyRef> corridor;
  std::vector<float> straight;

  // Follows the mesh's latest build; false when nothing is walkable.
  bool sync() {
    if (!snap || snap->version != shared->version.load(std::memory_order_acquire)) {
      snap = shared->get();
      if (snap->mesh && dtStatusFailed(query->init(snap->mesh.get(), shared->settings.max_search_nodes)))
        throw NavMeshError("NavQuery: Detour could not make its query (out of memory)");
    }
    return snap->mesh != nullptr;
  }

  // The walkable point nearest p within search_distance, and its polygon.
  std::optional<MeshPoint> snap_point(glm::vec2 p) const {
    const float r = shared->settings.search_distance;
    const float centre[3] = {p.x, 0.0f, p.y}, extents[3] = {r, 1.0f, r};
    MeshPoint out;
    if (dtStatusFailed(query->findNearestPoly(centre, extents, &filter, &out.ref, out.pos.data())) || out.ref == 0)
      return std::nullopt;
    if (glm::distance(out.floor(), p) > r) return std::nullopt;  // in the search box's corner
    return out;
  }

  int poly_index(dtPolyRef ref) const {
    unsigned salt = 0, tile = 0, poly = 0;
    snap->mesh->decodePolyId(ref, salt, tile, poly);
    return static_cast<int>(poly);
  }

  // The shortest path; to the reachable point nearest the goal when the goal's
  // polygon is cut off from the start's.
  std::optional<Path> route(const MeshPoint& from, const MeshPoint& to) {
    if (!shared->settings.exact_paths) return detour_route(from, to);
    const SearchMesh& m = snap->search;
    const int sp = poly_index(from.ref);
    int gp = poly_index(to.ref);
    const glm::dvec2 start(from.floor()), wanted(to.floor());
    glm::dvec2 goal = wanted;
    const bool reached = m.component[sp] == m.component[gp];
    if (!reached) {
      double best = DBL_MAX;
      for (int p = 0; p < m.polygons(); ++p) {
        if (m.component[p] != m.component[sp]) continue;
        const glm::dvec2 c = m.closest_point(p, wanted);
        if (glm::distance(c, wanted) < best) best = glm::distance(c, wanted), gp = p, goal = c;
      }
    }
    const detail::PathSearch::Goal goals[1] = {{gp, goal}};
    const auto found = search.run(m, sp, start, goals, kMaxSearchNodes);
    if (!found) return detour_route(from, to);
    Path path;
    path.reached = reached;
    for (const glm::dvec2 c : found->path) path.corners.emplace_back(c);
    finish(path);
    return path;
  }

  // The shortest path to the nearest of `goals` (points on the mesh), one search;
  // its index. Detour's way (a search each) when asked for or when this gives up.
  std::optional<std::pair<Path, std::size_t>> route_to_nearest(const MeshPoint& from,
                                                               std::span<const MeshPoint> goals) {
    std::optional<std::pair<Path, std::size_t>> best;
    if (shared->settings.exact_paths) {
      std::vector<detail::PathSearch::Goal> gs;
      for (const MeshPoint& g : goals) gs.push_back({poly_index(g.ref), glm::dvec2(g.floor())});
      if (const auto found = search.run(snap->search, poly_index(from.ref), glm::dvec2(from.floor()), gs,
                                        kMaxSearchNodes)) {
        best.emplace(Path{}, found->goal);
        best->first.reached = true;
        for (const glm::dvec2 c : found->path) best->first.corners.emplace_back(c);
        finish(best->first);
        return best;
      }
      // None: no goal is reachable, or the search gave up (then Detour's answer).
      const int c = snap->search.component[poly_index(from.ref)];
      if (std::none_of(gs.begin(), gs.end(), [&](const auto& g) { return snap->search.component[g.poly] == c; }))
        return std::nullopt;
    }
    for (std::size_t i = 0; i < goals.size(); ++i) {
      std::optional<Path> p = detour_route(from, goals[i]);
      if (p && p->reached && (!best || p->length < best->first.length)) best.emplace(std::move(*p), i);
    }
    return best;
  }

  // Detour's A* and string pulling: when asked for, or when the search above gives up.
  std::optional<Path> detour_route(const MeshPoint& from, MeshPoint to) {
    const auto cap = static_cast<std::size_t>(shared->settings.max_search_nodes);
    corridor.resize(cap);
    int n = 0;
    if (dtStatusFailed(query->findPath(from.ref, to.ref, from.pos.data(), to.pos.data(), &filter, corridor.data(), &n,
                                       static_cast<int>(cap))) ||
        n == 0)
      return std::nullopt;
    const dtPolyRef last = corridor[static_cast<std::size_t>(n - 1)];
    Path path;
    path.reached = last == to.ref;
    if (!path.reached) {
      // Detour ends a partial corridor in the polygon nearest the goal; end at its point nearest the goal.
      std::array<float, 3> end{};
      if (dtStatusFailed(query->closestPointOnPoly(last, to.pos.data(), end.data(), nullptr))) return std::nullopt;
      to.pos = end;
    }
    straight.resize(3 * (cap + 2));
    int m = 0;
    if (dtStatusFailed(query->findStraightPath(from.pos.data(), to.pos.data(), corridor.data(), n, straight.data(),
                                               nullptr, nullptr, &m, static_cast<int>(cap + 2))) ||
        m == 0)
      return std::nullopt;
    for (std::size_t i = 0; i < static_cast<std::size_t>(m); ++i)
      path.corners.emplace_back(straight[3 * i], straight[3 * i + 2]);
    finish(path);
    return path;
  }

  // Length and doors of a path whose corners are set.
  void finish(Path& path) const {
    if (path.corners.size() == 1) path.corners.push_back(path.corners.front());
    std::vector<std::pair<double, std::size_t>> crossings;  // (where along the corners, door)
    for (std::size_t i = 1; i < path.corners.size(); ++i) {
      const glm::vec2 a = path.corners[i - 1], b = path.corners[i];
      path.length += glm::distance(a, b);
      for (std::size_t k = 0; k < shared->doors.size(); ++k)
        if (const auto t = crossing(a, b, shared->doors[k].a, shared->doors[k].b))
          crossings.emplace_back(static_cast<double>(i - 1) + *t, k);
    }
    std::sort(crossings.begin(), crossings.end());
    for (const auto& [at, k] : crossings)
      if (path.doors.empty() || path.doors.back() != k) path.doors.push_back(k);
  }
};

NavQuery::NavQuery(const NavMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->shared = mesh.impl_->shared;
  if (!impl_->query) throw NavMeshError("NavQuery: Detour could not make its query (out of memory)");
}
NavQuery::~NavQuery() = default;
NavQuery::NavQuery(NavQuery&&) noexcept = default;
NavQuery& NavQuery::operator=(NavQuery&&) noexcept = default;

std::uint64_t NavQuery::version() const { return impl_->snap ? impl_->snap->version : 0; }

std::optional<Path> NavQuery::find_path(glm::vec2 from, glm::vec2 to) {
  if (!impl_->sync()) return std::nullopt;
  const auto a = impl_->snap_point(from), b = impl_->snap_point(to);
  if (!a || !b) return std::nullopt;
  return impl_->route(*a, *b);
}

std::optional<glm::vec2> NavQuery::nearest(glm::vec2 p) {
  if (!impl_->sync()) return std::nullopt;
  const auto a = impl_->snap_point(p);
  if (!a) return std::nullopt;
  return a->floor();
}

bool NavQuery::clear_line(glm::vec2 a, glm::vec2 b) {
  if (!impl_->sync()) return false;
  const auto s = impl_->snap_point(a);
  if (!s) return false;
  const float end[3] = {b.x, 0.0f, b.y};
  float t = 0, normal[3];
  if (dtStatusFailed(
          impl_->query->raycast(s->ref, s->pos.data(), end, &impl_->filter, &t, normal, nullptr, nullptr, 0)))
    return false;
  return t == FLT_MAX;  // Detour: no wall hit before `end`
}

std::optional<ExitPath> NavQuery::path_to_nearest_exit(glm::vec2 from, std::span<const std::size_t> exits) {
  if (!impl_->sync()) return std::nullopt;
  const std::size_t ne = impl_->shared->exits.size();
  for (const std::size_t e : exits)
    if (e >= ne)
      throw NavMeshError("NavQuery::path_to_nearest_exit: exit " + std::to_string(e) + " out of range (" +
                         std::to_string(ne) + " exits)");
  const auto a = impl_->snap_point(from);
  if (!a) return std::nullopt;
  // The open ones of the exits asked for, each by the mesh point nearest its middle.
  std::vector<std::size_t> which;
  std::vector<MeshPoint> goals;
  auto consider = [&](std::size_t e) {
    if (!impl_->snap->exits_open[e]) return;
    const PlanExit& x = impl_->shared->exits[e];
    if (const auto b = impl_->snap_point(0.5f * (x.a + x.b))) which.push_back(e), goals.push_back(*b);
  };
  if (exits.empty())
    for (std::size_t e = 0; e < ne; ++e) consider(e);
  else {
    std::vector<std::size_t> order(exits.begin(), exits.end());
    std::sort(order.begin(), order.end());  // a tie goes to the lower index whatever the order given
    order.erase(std::unique(order.begin(), order.end()), order.end());
    for (const std::size_t e : order) consider(e);
  }
  auto found = impl_->route_to_nearest(*a, goals);
  if (!found) return std::nullopt;
  return ExitPath{which[found->second], std::move(found->first)};
}

}  // namespace simhuman::crowd
