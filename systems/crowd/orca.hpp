// Reciprocal collision avoidance for crowds: ORCA, after J. van den Berg, S. J. Guy,
// M. Lin and D. Manocha, "Reciprocal n-Body Collision Avoidance", Robotics Research
// (ISRR 2009), Springer Tracts in Advanced Robotics 70, 2011, pp. 3–19.
//
// Each agent takes the velocity nearest to the one it would like (its preferred
// velocity) among those that the other agents and the walls permit for a time
// horizon. Every neighbour contributes one half-plane of permitted velocities (the
// paper's ORCA^τ_{A|B}: through the current velocity moved by half of u, u being
// the way from the current relative velocity to the nearest boundary point of the
// truncated velocity obstacle — reciprocity: each of the two agents takes half of
// the avoidance), every nearby wall edge one more (the paper's static obstacles:
// the whole avoidance, relative to velocity 0, with its own, shorter horizon); a
// 2-D linear program then finds the velocity. When the half-planes leave nothing
// inside the speed limit (dense crowds), a 3-D linear program takes the velocity
// that breaks the agents' half-planes by the least, the walls' half-planes staying
// hard (the paper's densely packed case).
//
// Two additions to the paper, both for crowds of people rather than robots:
// - Contacts. The paper's guarantee holds only while the 2-D program is feasible;
//   in its dense case agents do push into each other (by several centimetres in a
//   circle of 100 or a busy corridor). So each agent also keeps, as hard as the
//   walls, one half-plane per neighbour it could reach within the step: it closes
//   at most half of their gap (plus orca_compression) within one step. The
//   neighbour does the same, so a pair never overlaps by more than
//   orca_compression, whatever the 3-D program chooses.
// - Keeping right. A constrained agent aims at its preferred velocity turned
//   clockwise by 0.2–0.3 rad (orca_velocity). Exactly symmetric encounters (two
//   people head-on, a circle swapping places) otherwise only brake and never steer,
//   and a shared side is what lets counter-flows form lanes instead of jamming.
// - Getting unstuck. Hard contacts can wedge agents (two flows meeting head-on in
//   a corridor): the program is feasible but its answer is nearly standing still.
//   An agent among others (any neighbour) that wants to walk (over 0.5 m/s) but
//   gets under a quarter of that aims instead at its preferred velocity turned by an
//   angle that is a hash of its index and position (deterministic, and new as soon
//   as it has moved), which shuffles a jam loose far more often than waiting does.
//   Dense counter-flows can still lock up.
//
// A pure kernel: it reads a snapshot of all agents and returns one agent's new
// velocity, so a caller computes every agent's in parallel, over any chunking, and
// applies them afterwards; the result is the same for any thread count. Units: m,
// s, m/s; floor coordinates as in components/floor_plan.hpp.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>

#include "systems/crowd/spatial_grid.hpp"

namespace simhuman::ecs {
class ThreadPool;
}

namespace simhuman::crowd {

/// One agent as ORCA sees it: a disc moving on the floor.
struct OrcaAgent {
  glm::vec2 position{0.0f};   ///< m
  glm::vec2 velocity{0.0f};   ///< m/s, the current one (what the others expect it to keep)
  glm::vec2 preferred{0.0f};  ///< m/s, where it wants to go and how fast
  float radius = 0.25f;       ///< m
  float max_speed = 1.6f;     ///< m/s
  /// The agent's stable number (CrowdMember::id): its keep-right angle and its way
  /// out of a jam are functions of it, so neither changes when others leave and the
  /// snapshot's order shifts, nor on a rank that holds only part of the crowd.
  /// kIndexId: its index in the snapshot.
  std::uint32_t id = kIndexId;
  static constexpr std::uint32_t kIndexId = 0xFFFFFFFFu;
};

/// Parameters of the avoidance (the paper's symbols in brackets). Defaults: the
/// usual crowd values (RVO2's examples, docs/crowds.md).
struct OrcaSettings {
  /// Other agents count as neighbours within this centre-to-centre distance, m.
  float neighbour_distance = 3;
  /// How far ahead collisions with other agents are avoided [τ], s. Longer: earlier,
  /// gentler avoidance but less freedom in a dense crowd.
  float time_horizon = 2;
  /// The same for walls and obstacles [τ for static obstacles], s. Shorter than
  /// time_horizon, so agents may walk close along a wall but slow down before it.
  float obstacle_time_horizon = 0.5;
  /// At most this many neighbours (the nearest; ties by index) constrain an agent.
  int max_neighbours = 10;
  /// Radius of the disc, half of it ahead of the agent, over which the local density
  /// is taken that slows it down (the density filter, docs/crowds.md §3.7), m.
  /// 0: off (pure ORCA; agents walk at their preferred speed wherever they can).
  float density_radius = 0;
};

/// How far two agents may press into each other, m (a body's give, and what lets
/// a packed crowd still shuffle): the contact half-planes allow overlaps up to this
/// and no deeper.
inline constexpr float orca_compression = 0.005f;

/// A fixed fraction in [0, 1) for a person (its index or id), the same on every
/// machine: Knuth's multiplicative hash, its top 16 bits. It spreads per-person
/// choices (the keep-right angle, a path corner's lane) without a random stream.
inline float person_fraction(std::uint32_t i) { return static_cast<float>((i * 2654435761u) >> 16) / 65536.0f; }

/// A half-plane of permitted velocities: those on the left of the directed line
/// through `point` along the unit `direction` (or on it).
struct OrcaLine {
  glm::vec2 point{0.0f};
  glm::vec2 direction{1.0f, 0.0f};
};

/// Per-thread working memory of orca_velocity. Its buffers grow to the largest
/// problem seen and are then reused, so a warm scratch makes calls allocation-free.
struct OrcaScratch {
  std::vector<GridNeighbour> neighbours;  ///< the nearest, [0, neighbour_count)
  std::size_t neighbour_count = 0;
  std::vector<std::uint32_t> edges;
  std::vector<OrcaLine> lines;
  std::size_t obstacle_lines = 0;   ///< lines[0, obstacle_lines) are the walls'
  std::vector<OrcaLine> projected;  ///< the 3-D program's per-line sub-problems
};

/// Linear program 1/2 (the paper's 2-D incremental program): the velocity inside the
/// disc |v| ≤ max_speed and every half-plane of `lines`, nearest to `target`; or
/// with `maximise_direction`, the point furthest along the unit vector `target`.
/// Returns lines.size() when feasible, with the answer in `result`; otherwise the
/// index of the first line that could not be met, `result` then meeting all earlier
/// ones.
std::size_t orca_linear_program2(std::span<const OrcaLine> lines, float max_speed, glm::vec2 target,
                                 bool maximise_direction, glm::vec2& result);

/// The 3-D fallback: starting from `result` (which meets lines [0, begin)), the
/// velocity in the disc that minimises the largest violation of lines [hard, n),
/// lines [0, hard) being met exactly (the walls' and contacts' half-planes).
/// `projected` is working memory.
void orca_linear_program3(std::span<const OrcaLine> lines, std::size_t hard, std::size_t begin, float max_speed,
                          glm::vec2& result, std::vector<OrcaLine>& projected);

/// The radius (m) within which agent `a` looks for wall edges: what it can reach
/// within the obstacle time horizon, plus its radius; edges further away cannot
/// constrain it.
float orca_obstacle_range(const OrcaAgent& a, const OrcaSettings& settings);

/// The half-planes of agent i into scratch.lines: the walls' (scratch.obstacle_lines
/// of them), then the contacts', then ORCA's, one per neighbour in order of
/// distance (scratch.neighbours). Returns the number of hard lines (walls and
/// contacts), which come first. Exposed for tests and debug drawing; orca_velocity
/// calls it.
std::size_t orca_lines(std::size_t i, std::span<const OrcaAgent> agents, const SpatialGrid& grid,
                       const ObstacleSet& obstacles, const OrcaSettings& settings, float dt, OrcaScratch& scratch);

/// Weidmann's fundamental diagram as a fraction of the free speed at density rho
/// (people / m²): 1 − exp(−1.913 (1/ρ − 1/5.4)), 0 from 5.4 /m² on, 1 at 0.
float weidmann_fraction(float rho);

/// The local density around agent i, people / m²: the other agents inside a disc of settings.density_radius centred half a radius ahead of it
/// along its preferred direction, over the part of the disc on the open side of
/// the nearest wall edge. 0 when the filter is off.
float orca_local_density(std::size_t i, std::span<const OrcaAgent> agents, const SpatialGrid& grid,
                         const ObstacleSet& obstacles, const OrcaSettings& settings, std::vector<std::uint32_t>& edges);

/// The new velocity of agent i, m/s, from the snapshot `agents` alone. `grid` indexes
/// the agents' positions (in the same order); `dt` is the step, s (> 0: agents that
/// already overlap are separated over one step, as the paper does). When nothing
/// constrains the agent its preferred velocity (capped at max_speed) is returned
/// as it is (its speed first capped at max_speed times weidmann_fraction of the
/// local density). Otherwise the linear program aims at the preferred velocity turned
/// clockwise (to the walker's right, x right and y up) by 0.2–0.3 rad, the angle a
/// fixed function of the agent's id (its index when it has none), so that even identical encounters differ a little; a stuck
/// agent aims elsewhere (see the file's head).
glm::vec2 orca_velocity(std::size_t i, std::span<const OrcaAgent> agents, const SpatialGrid& grid,
                        const ObstacleSet& obstacles, const OrcaSettings& settings, float dt, OrcaScratch& scratch);

/// Working memory of orca_step: the agents' grid and one OrcaScratch per chunk.
struct OrcaStepScratch {
  SpatialGrid grid;
  std::vector<OrcaScratch> chunks;
};

/// A grid cell size (m) that suits k-nearest queries in crowds: about a third of the
/// neighbour distance, so a query scans a few short rows even when dense.
float orca_grid_cell(const OrcaSettings& settings);

/// Every agent's new velocity into out[0, agents.size()): builds the grid over the
/// agents' positions, then orca_velocity for each, over `pool` when given (chunks of
/// agents in parallel; identical results for any pool size). With `only`, just the
/// agents of those indices (the others are neighbours only: a rank's ghosts), their
/// out entries written and the rest left alone. The kernel allocates nothing once
/// `scratch` is warm; a pool's parallel_for itself allocates a little bookkeeping
/// per call.
void orca_step(std::span<const OrcaAgent> agents, std::span<glm::vec2> out, const ObstacleSet& obstacles,
               const OrcaSettings& settings, float dt, OrcaStepScratch& scratch, ecs::ThreadPool* pool = nullptr,
               std::span<const std::uint32_t> only = {});

}  // namespace simhuman::crowd
