// The crowd's systems and plugin: people of a floor plan (components/crowd.hpp)
// navigate on its navigation mesh, avoid each other and the walls (ORCA), are
// walked there by the walk machine, leave by the exits, and are measured.
//
//   system            set          reads / writes
//   crowd.events      Plan         the plan's timed events: doors, exits, the fire (CrowdScene)
//   crowd.navigate    Plan         CrowdMember, NavPath, PreferredVelocity (parallel)
//   crowd.avoid       Steer        a snapshot of every CrowdMotion -> RequestedVelocity (parallel)
//   crowd.realise     Steer        RequestedVelocity -> Walker inputs (parallel)
//   crowd.points      Locomotion   PointMover people follow RequestedVelocity
//   crowd.sense       Measure      RootTransform -> CrowdMotion (parallel)
//   crowd.exits       Interact     crossing an exit: PersonLeft, the person is removed
//   crowd.halo        Record       a distributed crowd's ghosts swapped (HaloLink; only on its ranks)
//   crowd.measure     Record       overlaps, walls, areas, lines, the density map (CrowdStats)
//
// Every per-person step is a typed system over a query, computed from the tick's
// snapshot and applied afterwards, so the result is the same for any thread count
// (and a rank of a distributed crowd can run the same systems over its share).
// The plugin needs "locomotion" (the walk machine) and "posing" (the skeleton).
#pragma once
#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "components/crowd.hpp"
#include "components/floor_plan.hpp"
#include "components/person.hpp"
#include "components/walk.hpp"
#include "ecs/app.hpp"
#include "ecs/resources.hpp"
#include "ecs/system.hpp"
#include "systems/crowd/navmesh.hpp"
#include "systems/crowd/orca.hpp"
#include "systems/crowd/realise.hpp"

namespace simhuman::crowd {

/// How the crowd behaves (docs/crowds.md).
struct CrowdSettings {
  OrcaSettings orca{.neighbour_distance = 6.0f,
                    .density_radius = 1.0f};  ///< 6 m, not ORCA's usual 3: docs/crowds.md §3.5; density §3.7
  /// m: the disc a person takes on the floor for the avoidance and the navigation
  /// mesh's clearance from walls (the scene's crowd.agent_radius). It is wider than
  /// the body itself (CrowdMember::radius, against which overlaps are measured):
  /// people keep a little space, and the walker, which realises a velocity over a
  /// step, has room to lag. A body wider than this uses its own radius plus 2 cm.
  float agent_radius = 0.25f;
  float corner_radius = 0.35f;  ///< m: a path corner closer than this is passed
  /// m: the most a person's path corner is moved off the wall it turns round, into
  /// the open (each person by its own fraction of the room there), so a crowd takes
  /// a corner or a door over its width rather than all at its inner edge.
  float corner_spread = 10.0f;
  float replan_interval = 3.0f;     ///< s between periodic re-plans of a path (staggered by id)
  float replan_spread = 1.0f;       ///< s over which people replan after the mesh changes (staggered by id)
  float arrive_slow_radius = 1.0f;  ///< m: people slow down within this of a goal they stay at
  float exit_reach = 0.1f;          ///< m beyond the body's radius: touching an exit's line this close is leaving
  /// s: how long a walker keeps its present motion at worst before it stands (the
  /// rest of a step, then the half step of stopping, at about 2 steps/s). Walkers
  /// whose present motion would meet a wall or someone within it brake.
  float brake_time = 0.8f;
  double fire_update = 0.5;      ///< s between updates of the navigation mesh for a growing fire
  double sample_interval = 0.5;  ///< s between samples of the areas, the people inside and the density map
  float density_cell = 0.5f;     ///< m, the side of a density map cell
};

/// A fire burning on the plan.
struct Fire {
  glm::vec2 centre{0.0f};
  float radius = 0, spread = 0, max_radius = 0;  ///< m, m/s, m
  double started = 0;                            ///< s
  float radius_at(double t) const;
};

/// One NavQuery per thread that asks, handed out and returned under a lock
/// (Detour's queries are not thread-safe; a person plans only now and then).
class NavQueryPool {
 public:
  explicit NavQueryPool(const NavMesh& mesh) : mesh_(&mesh) {}
  std::unique_ptr<NavQuery> take() const;
  void give(std::unique_ptr<NavQuery> q) const;

 private:
  const NavMesh* mesh_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<NavQuery>> free_;
};

/// The crowd's scene: the plan, its navigation mesh, what the events changed, and
/// the avoidance's obstacles. A resource; crowd.events is its only writer.
struct CrowdScene {
  std::shared_ptr<const FloorPlan> plan;
  CrowdSettings settings;
  std::unique_ptr<NavMesh> navmesh;
  std::unique_ptr<NavQueryPool> queries;
  std::vector<bool> door_open, exit_open;  ///< as the events left them
  std::vector<Fire> fires;
  std::size_t next_event = 0;  ///< plan.events are taken in time order (sorted at make_crowd_scene)
  std::vector<std::size_t> event_order;
  double last_fire_update = -1e9;
  /// The avoidance's obstacles: the solids (walls, obstacles, closed doors and
  /// exits) and the floor's edge with the open exits cut out of it.
  ObstacleSet obstacles;
  std::vector<PlanPolygon> solids;  ///< the solid polygons, for the measurements
  /// The exits' lines, indexed to find those near a person (exit_of_edge: the exit
  /// of each of its edges, two per exit): crowd.exits looks only at those, not at
  /// every exit of a big plan.
  ObstacleSet exit_lines;
  std::vector<std::uint32_t> exit_of_edge;
};

/// Builds the scene: the navigation mesh (for settings.agent_radius), the
/// obstacles. Throws NavMeshError when nothing is walkable.
CrowdScene make_crowd_scene(std::shared_ptr<const FloorPlan> plan, const CrowdSettings& settings);
/// The radius the avoidance gives a person of body radius `body` (m).
inline float avoidance_radius(const CrowdSettings& s, float body) { return std::max(s.agent_radius, body + 0.02f); }

/// The floor's edge as segments (2-point polygons, solid on both sides), with the
/// parts where an open exit lies on it cut out, so people can walk out there.
std::vector<PlanPolygon> floor_edges(const FloorPlan& plan, const std::vector<bool>& exit_open);

/// An exit's count.
struct ExitCount {
  std::uint32_t count = 0;
  double first = -1, last = -1;  ///< s, first and last person out (−1: nobody yet)
};
/// One sample of a measuring area.
struct AreaSample {
  double time = 0;
  std::uint32_t people = 0;
  float density = 0;  ///< people / m²
  float speed = 0;    ///< m/s, mean over the people inside (0 when empty)
};
/// A density map of the plan: person-seconds per cell (divide by the cell's area
/// and the time for the mean density).
struct DensityMap {
  glm::vec2 origin{0.0f};
  float cell = 0.5f;
  int width = 0, height = 0;
  std::vector<float> person_seconds;  ///< row-major, width × height
  double seconds = 0;                 ///< time covered
};
/// What the crowd did (a resource; crowd.exits and crowd.measure write it).
struct CrowdStats {
  std::uint32_t people = 0;   ///< spawned
  std::uint32_t left = 0;     ///< out by an exit
  std::uint32_t arrived = 0;  ///< stayed at a goal
  std::vector<ExitCount> exits;
  std::vector<std::uint32_t> line_crossings;             ///< per plan line
  std::vector<std::vector<AreaSample>> areas;            ///< per plan area
  std::vector<double> travel_times;                      ///< s, each person who left or arrived
  std::vector<std::pair<double, std::uint32_t>> inside;  ///< (s, people still on the plan)
  /// Pairs of bodies overlapping more than 1 cm (summed over ticks), and the deepest overlap, m.
  std::uint64_t overlaps_deeper_than_1cm = 0;
  float max_overlap = 0;
  /// People more than 1 cm into a wall, obstacle or closed door (summed over ticks), and the deepest, m.
  std::uint64_t inside_walls = 0;
  float max_wall_depth = 0;
  /// The largest foot skate of any walker's finished step (FootSkate::max), m, and
  /// the steps measured, over everyone who walked (those who left included).
  float max_foot_skate = 0;
  std::uint64_t skate_steps = 0;
  DensityMap density;
  double last_sample = -1e9;
  std::uint64_t ticks = 0;
};

/// Someone another process moves, near enough to this one's people to matter (a
/// distributed crowd's halo, systems/crowd/distributed.hpp): what the avoidance
/// and the measurements read of a neighbour, as crowd.sense left it at the end of
/// the last tick (its CrowdMotion and body radius). 24 bytes.
struct Ghost {
  std::uint32_t id = 0;      ///< CrowdMember::id
  glm::vec2 position{0.0f};  ///< m, CrowdMotion::position
  glm::vec2 velocity{0.0f};  ///< m/s, CrowdMotion::velocity
  float radius = 0.2f;       ///< m, CrowdMember::radius
};
/// The ghosts for this tick (a resource that only a rank of a distributed crowd
/// has): crowd.avoid takes them as neighbours, crowd.measure as the other side of
/// a contact. They are written between crowd.exits and crowd.measure (by the halo
/// exchange, HaloLink), so they hold the same tick's positions as the people here.
struct CrowdGhosts {
  std::vector<Ghost> people;
};
/// The halo exchange's hook (a resource of a distributed crowd's rank): called
/// once per tick by crowd.halo with this process's people that are still on the
/// plan, as ghosts, to fill CrowdGhosts with the other processes' people near this
/// one's region. Every rank calls it in the same tick (it is a collective).
struct HaloLink {
  std::function<void(std::span<const Ghost> mine, CrowdGhosts& ghosts)> exchange;
};

/// The plan's events due by `now` (s): doors and exits open and close, fires start
/// and the navigation mesh is updated for them. A function of time alone (called
/// for every tick in order, it leaves the same scene), which is how a resumed run
/// (checkpoint.hpp) rebuilds the plan's state.
void advance_plan(CrowdScene& scene, double now);

/// The systems (see the table above). Each is a plain function over queries.
void crowd_events_system(ecs::Res<CrowdScene> scene, ecs::Res<const ecs::Time> time);
void crowd_navigate_system(ecs::Query<CrowdMember, const CrowdMotion, NavPath, PreferredVelocity> people,
                           ecs::Res<const CrowdScene> scene, ecs::Res<const ecs::Time> time);
/// The avoidance's working memory (a Local of crowd.avoid).
struct AvoidScratch {
  /// The snapshot in id order, this process's people and the ghosts together.
  std::vector<OrcaAgent> agents;
  std::vector<std::uint32_t> owned;  ///< snapshot indices of this process's people, in id order
  std::vector<std::uint32_t> at;     ///< per person in query order, its snapshot index
  std::vector<std::uint32_t> slot;   ///< per id, its place among the gathered (kept for its capacity)
  std::vector<OrcaAgent> gathered;   ///< in query order, then the ghosts
  std::vector<float> gathered_body;
  std::vector<std::uint8_t> gathered_walks;
  std::vector<glm::vec2> out;
  std::vector<float> body;          ///< body radii, m
  std::vector<std::uint8_t> walks;  ///< 1: a walker (brakes), 0: a point mover
  std::vector<std::uint8_t> brake;
  std::vector<float> room;   ///< RequestedVelocity::room
  std::vector<float> ahead;  ///< RequestedVelocity::ahead
  /// RequestedVelocity::nearby, kNearby per person
  std::vector<glm::vec3> nearby;
  std::vector<std::uint8_t> nearby_count;
  OrcaStepScratch orca;
};
void crowd_avoid_system(ecs::Query<const CrowdMember, const CrowdMotion, const PreferredVelocity, RequestedVelocity,
                                   ecs::Opt<const PointMover>>
                            people,
                        ecs::Res<const CrowdScene> scene, ecs::Res<const ecs::Time> time,
                        ecs::OptRes<const CrowdGhosts> ghosts, ecs::Local<AvoidScratch> scratch);
/// The halo exchange (with a HaloLink): this process's people still on the plan
/// go out as ghosts, the others' near this region come in.
void crowd_halo_system(ecs::Query<const CrowdMember, const CrowdMotion> people, ecs::Res<const HaloLink> link,
                       ecs::Res<CrowdGhosts> ghosts, ecs::Local<std::vector<Ghost>> mine);
void crowd_exit_system(ecs::Query<CrowdMember, const CrowdMotion, ecs::Opt<const FootSkate>> people,
                       ecs::Res<const CrowdScene> scene, ecs::Res<CrowdStats> stats, ecs::Res<const ecs::Time> time,
                       ecs::EventWriter<PersonLeft> left, ecs::EventWriter<PersonArrived> arrived, ecs::Commands cmd,
                       ecs::Local<std::vector<std::uint32_t>> near);
/// The measurements' working memory (a Local of crowd.measure).
struct MeasureScratch {
  std::vector<glm::vec2> position, velocity, previous;
  std::vector<float> radius;
  /// Ids of the people above; after them in position and radius (and the grid), the ghosts.
  std::vector<std::uint32_t> id;
  SpatialGrid grid;
  std::vector<std::uint32_t> edges;
};
void crowd_measure_system(ecs::Query<const CrowdMember, const CrowdMotion, ecs::Opt<const FootSkate>> people,
                          ecs::Res<const CrowdScene> scene, ecs::Res<CrowdStats> stats, ecs::Res<const ecs::Time> time,
                          ecs::OptRes<const CrowdGhosts> ghosts, ecs::Local<MeasureScratch> scratch);

/// The crowd plugin: the CrowdStats resource, the PersonLeft / PersonArrived events
/// and the systems above. The CrowdScene resource is the caller's (make_crowd_scene).
class CrowdPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "crowd"; }
  std::vector<std::string> dependencies() const override { return {"locomotion", "posing"}; }
  void build(ecs::App& app) override;
};

}  // namespace simhuman::crowd
