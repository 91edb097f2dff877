// The navigation mesh of a floor plan: where a person of a given radius can walk,
// built once with Recast from a FloorPlan (walkable floor minus walls, obstacles and
// closed doors, shrunk by the radius), and path queries on it: the exact shortest
// path over its polygons (systems/crowd/any_angle.hpp; the corners a string pulled
// tight would make), Detour for moving points onto it and for straight lines. What
// changes while a crowd runs (a door closed or opened, the fire's reach) rebuilds
// the mesh from a cached rasterisation and bumps version(), so an agent that planned
// on an older version knows to replan.
//
// Threads: a NavMesh is shared; Detour's query object is not thread-safe, so every
// thread makes its own NavQuery. A query always answers on one whole mesh: a change
// made meanwhile (on another thread) is seen by the next query. The mutators
// (set_door_open ...) must not run concurrently with each other.
//
// Coordinates are the plan's floor coordinates: glm::vec2 (x, z), metres.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec2.hpp>

#include "components/floor_plan.hpp"
#include "ecs/error.hpp"

namespace simhuman::crowd {

/// Building a mesh failed: the plan has no walkable area (after shrinking by the
/// radius), the settings are out of range, or Recast / Detour failed (their message
/// is quoted).
class NavMeshError : public ecs::Error {
 public:
  using ecs::Error::Error;
};

/// How the mesh is built. The defaults suit people (radius 0.25 m).
struct NavMeshSettings {
  /// m. People keep this far from walls, obstacles, closed doors and blocked
  /// circles: the walkable area is shrunk by it, so a path's corners are centre
  /// positions.
  float agent_radius = 0.25f;
  /// m, the side of Recast's square cells. The walkable area shrinks by whole
  /// cells, ceil(radius / cell): 5 at the defaults, exactly the radius. A solid
  /// blocks every cell it overlaps, so the clearance from it is the radius when it
  /// lies on the 5 cm grid and up to a cell more when not; the floor's own edge
  /// lands within half a cell. So a 0.9 m door keeps 0.4 m to pass through (0.3 m
  /// off the grid) and a 1 m door 0.5 m. 0.1 m cells would shrink by 0.3 m (3
  /// cells), leaving a 0.9 m door 0.3 m (0.1 m off the grid) and a 0.7 m door
  /// nothing. The cost is cells: a 30 m × 20 m building is 600 × 400, rebuilt in
  /// about 11 ms of CPU (bench/crowd_nav_bench.cpp; 3.4 ms at 0.1 m).
  float cell_size = 0.05f;
  /// Vertices per mesh polygon, 3..6 (Detour's limit). More: fewer, larger polygons
  /// (fewer search nodes).
  int max_vertices_per_polygon = 6;
  /// m, the longest a polygon's edge along a wall may be; 0: no limit. Limits make
  /// more polygons and slower searches; the exact paths do not need them (Detour's
  /// A*, which costs edge midpoints, is worse with 3 m than with none).
  float max_edge_length = 0.0f;
  /// m, how far a simplified boundary edge may stray from the cell outline. Path
  /// corners sit on outline vertices; the straight legs between them may pass this
  /// much nearer a wall. Below about 0.7 cells a diagonal wall keeps every step of
  /// its staircase (many tiny polygons).
  float max_simplification_error = 0.05f;
  /// m², isolated walkable pieces smaller than this are dropped (specks the cells
  /// leave in corners); a room so small nobody fits is no loss.
  float min_island_area = 0.04f;
  /// m², regions smaller than this merge into a neighbour (fewer polygons).
  float merge_region_area = 1.0f;
  /// m, the depth (across its segment) of a closed door's or exit's block, as
  /// solid_polygons(plan, closed, door_thickness) draws it for the avoidance.
  float door_thickness = 0.2f;
  /// m, how far from the mesh a query point may lie and still be moved onto it
  /// (a person the avoidance pushed into the clearance band, a goal drawn against
  /// a wall). Farther: the point is off the mesh.
  float search_distance = 1.0f;
  /// Paths are the exact shortest over the mesh's polygons (Polyanya, see
  /// systems/crowd/any_angle.hpp). False: Detour's A* with its string pulling,
  /// which costs polygons by their edges' midpoints and so may go round the far
  /// side of a table (on the bench's office 1.8 % of paths over 1 % longer, the
  /// worst 12.6 %; about 3.5 times faster; kept to compare against).
  bool exact_paths = true;
  /// Nodes of Detour's A* per NavQuery (its limit 65535): the most polygons one of
  /// its searches may visit; one that runs out returns its best partial path.
  int max_search_nodes = 8192;
};

/// A disc nobody may enter (the fire's reach), floor coordinates.
struct BlockedCircle {
  glm::vec2 centre{0.0f};  ///< m
  float radius = 0;        ///< m
  friend bool operator==(const BlockedCircle&, const BlockedCircle&) = default;
};

/// What may change in a mesh after it is built.
struct NavState {
  std::vector<bool> doors_open;  ///< one per plan door
  std::vector<bool> exits_open;  ///< one per plan exit
  std::vector<BlockedCircle> blocked;
  friend bool operator==(const NavState&, const NavState&) = default;
};

/// Figures of the current mesh.
struct NavMeshStats {
  int grid_width = 0, grid_height = 0;  ///< cells
  int polygons = 0, vertices = 0;       ///< of the Detour mesh (0 when nothing is walkable)
  double first_build_ms = 0;            ///< the constructor's whole build: rasterising and the rest
  double last_build_ms = 0;             ///< the latest (re)build from the cached rasterisation
};

namespace detail {
struct NavShared;
}

/// The navigation mesh of one plan for one agent radius.
class NavMesh {
 public:
  /// Builds the mesh with the plan's doors and exits open or closed as it says
  /// and nothing blocked. Throws NavMeshError (see there).
  explicit NavMesh(const FloorPlan& plan, const NavMeshSettings& settings = {});
  ~NavMesh();
  NavMesh(NavMesh&&) noexcept;
  NavMesh& operator=(NavMesh&&) noexcept;
  NavMesh(const NavMesh&) = delete;
  NavMesh& operator=(const NavMesh&) = delete;

  const NavMeshSettings& settings() const;
  /// Changes (starting at 1) each time the mesh is rebuilt: paths planned on
  /// another version may be wrong.
  std::uint64_t version() const;
  const NavState& state() const;
  NavMeshStats stats() const;
  std::size_t door_count() const;
  std::size_t exit_count() const;
  /// The plan's exit `i` (for its segment and name).
  const PlanExit& exit(std::size_t i) const;
  /// The current mesh's convex polygons, counter-clockwise, floor (x, z) in m (for
  /// drawing it, and for tests).
  std::vector<PlanPolygon> polygons() const;

  /// Opens or closes a door (a plan door's index) or exit; a closed one blocks
  /// like a wall. Rebuilds the mesh (and bumps version()) only when it changes
  /// something; returns whether it did. Throws NavMeshError for an index out of range.
  bool set_door_open(std::size_t door, bool open);
  bool set_exit_open(std::size_t exit, bool open);
  /// Replaces the blocked discs (people keep agent_radius from their edge too).
  /// Rebuilds only when they differ from the current ones; a growing fire should
  /// call this a few times a second at most (each rebuild costs a few ms and makes
  /// every agent replan).
  bool set_blocked_circles(std::span<const BlockedCircle> circles);
  /// All of it at once (one rebuild). Throws NavMeshError when the door or exit
  /// counts differ from the plan's.
  bool set_state(NavState state);

 private:
  friend class NavQuery;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A walkable path.
struct Path {
  /// Floor (x, z), m: the start (moved onto the mesh), every turn, the end; at
  /// least two points (equal when start and end are).
  std::vector<glm::vec2> corners;
  float length = 0;  ///< m, along the corners
  /// The path ends at the goal (moved onto the mesh). False: the goal cannot be
  /// reached and the path ends at the reachable point nearest to it.
  bool reached = false;
  /// The plan's doors (indices) the path goes through (crosses their segment), in order.
  std::vector<std::size_t> doors;
};

/// The way to an exit.
struct ExitPath {
  std::size_t exit = 0;  ///< the plan's exit index
  Path path;             ///< ends on the mesh next to the exit's midpoint (about agent_radius inside)
};

/// Path queries on a NavMesh, for one thread. It follows the mesh's rebuilds by
/// itself and may outlive the NavMesh (it keeps the last mesh it saw). Costs, on
/// the bench's 30 m × 20 m office: find_path about 19 µs, path_to_nearest_exit
/// (four exits) about 7 µs, of CPU on this project's 2-core machine.
class NavQuery {
 public:
  explicit NavQuery(const NavMesh& mesh);
  ~NavQuery();
  NavQuery(NavQuery&&) noexcept;
  NavQuery& operator=(NavQuery&&) noexcept;
  NavQuery(const NavQuery&) = delete;
  NavQuery& operator=(const NavQuery&) = delete;

  /// The shortest path from `from` to `to`. Both are first moved onto the mesh
  /// (within search_distance); none: either is off the mesh (or nothing is
  /// walkable). An unreachable goal gives a path with reached = false to the
  /// reachable point nearest it.
  std::optional<Path> find_path(glm::vec2 from, glm::vec2 to);
  /// The walkable point nearest to `p` within search_distance; none: off the mesh.
  std::optional<glm::vec2> nearest(glm::vec2 p);
  /// Whether a person can walk in a straight line from `a` (moved onto the mesh)
  /// to `b` keeping agent_radius from everything solid. False when either is off
  /// the mesh.
  bool clear_line(glm::vec2 a, glm::vec2 b);
  /// The shortest path to an open exit, among `exits` (plan exit indices; empty:
  /// all of them), found in one search for all of them. Exits that cannot be
  /// reached are skipped; none: no exit can be reached (or `from` is off the
  /// mesh). A tie goes to the lower index. Throws NavMeshError for an index out of
  /// range.
  std::optional<ExitPath> path_to_nearest_exit(glm::vec2 from, std::span<const std::size_t> exits = {});
  /// The mesh version the last answer came from (0 before the first).
  std::uint64_t version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simhuman::crowd
