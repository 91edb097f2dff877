// Tests of systems/crowd/orca.hpp and spatial_grid.hpp: the grid and obstacle
// queries against brute force, the linear programs on known cases, and scenes that
// integrate positions kinematically (p += v·dt, dt = 0.05 s, velocity = ORCA's)
// with preferred velocities towards goals at 1.34 m/s (Weidmann's mean free walking
// speed), checking overlaps, walls, arrival and determinism across thread counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>
#include <numbers>
#include <random>
#include <vector>

#include "components/floor_plan.hpp"
#include "ecs/thread_pool.hpp"
#include "systems/crowd/orca.hpp"
#include "systems/crowd/spatial_grid.hpp"

// Counts allocations, to check that warm kernels allocate nothing. Not inlined, so
// GCC does not pair the malloc and free inside them with new and delete at call
// sites (-Wmismatched-new-delete).
namespace {
std::atomic<long> g_allocations{0};
}
[[gnu::noinline]] void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

using namespace simhuman;
using namespace simhuman::crowd;

constexpr float dt = 0.05f;          // s
constexpr float walk_speed = 1.34f;  // m/s
constexpr float arrived = 0.1f;      // m: at the goal within this
constexpr float tolerance = 0.01f;   // m: the deepest overlap or wall contact allowed

// Towards the goal at walking speed, slowing over the last 1.34 m (speed =
// distance per second) so an agent arrives without overshooting.
glm::vec2 towards(glm::vec2 p, glm::vec2 goal) {
  const glm::vec2 d = goal - p;
  const float len = glm::length(d);
  if (len < 1e-6f) return glm::vec2(0.0f);
  return d / len * std::min(walk_speed, len / 1.0f);
}

struct Scene {
  std::vector<OrcaAgent> agents;
  std::vector<glm::vec2> goals;
  std::vector<PlanPolygon> solids;  // for the wall checks
  ObstacleSet obstacles;
  OrcaSettings settings;
  OrcaStepScratch scratch;
  std::vector<glm::vec2> out;
  std::vector<int> arrival;  // step of arrival, -1 not yet
  int steps = 0;
  float worst_overlap = 0;  // m, over every step
  float worst_wall = 0;     // m, how far any agent came inside radius − distance of an edge
  bool inside_solid = false;

  void add(glm::vec2 p, glm::vec2 goal, float radius = 0.25f) {
    OrcaAgent a;
    a.position = p;
    a.radius = radius;
    a.max_speed = 1.6f;
    agents.push_back(a);
    goals.push_back(goal);
    arrival.push_back(-1);
  }
  void set_solids(std::vector<PlanPolygon> polygons) {
    solids = std::move(polygons);
    obstacles.build(solids);
  }

  // `pool`: nullptr or a thread pool (a template, so that this shared helper does
  // not name one and the ctest label "threads" goes to the tests that start one).
  template <class Pool = std::nullptr_t>
  void step(Pool pool = nullptr) {
    for (std::size_t i = 0; i < agents.size(); ++i) agents[i].preferred = towards(agents[i].position, goals[i]);
    out.resize(agents.size());
    orca_step(agents, out, obstacles, settings, dt, scratch, pool);
    for (std::size_t i = 0; i < agents.size(); ++i) {
      agents[i].velocity = out[i];
      agents[i].position += out[i] * dt;
    }
    ++steps;
    check();
  }
  void check() {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      if (arrival[i] < 0 && glm::distance(agents[i].position, goals[i]) < arrived) arrival[i] = steps;
      for (std::size_t j = i + 1; j < agents.size(); ++j)
        worst_overlap = std::max(worst_overlap, agents[i].radius + agents[j].radius -
                                                    glm::distance(agents[i].position, agents[j].position));
      for (const PlanPolygon& s : solids) {
        // A clockwise outline is solid outside: being inside it is fine.
        const bool solid_inside = signed_area(s) > 0;
        if (s.size() >= 3 && contains(s, agents[i].position) == solid_inside) inside_solid = true;
        for (std::size_t k = 0; k < s.size(); ++k)
          worst_wall = std::max(worst_wall, agents[i].radius -
                                                distance_to_segment(s[k], s[(k + 1) % s.size()], agents[i].position));
      }
    }
  }
  bool all_arrived() const {
    return std::all_of(arrival.begin(), arrival.end(), [](int a) { return a >= 0; });
  }
  // Runs until everyone has arrived or `limit` steps have passed.
  template <class Pool = std::nullptr_t>
  void run(int limit, Pool pool = nullptr) {
    while (steps < limit && !all_arrived()) step(pool);
  }
};

// Steps one agent alone takes from `from` to within `arrived` of `to`.
int free_walk_steps(glm::vec2 from, glm::vec2 to) {
  int steps = 0;
  for (glm::vec2 p = from; glm::distance(p, to) >= arrived; ++steps) p += towards(p, to) * dt;
  return steps;
}

// Everyone arrived within twice the time they would take alone.
void expect_arrival_within_twice_free_walk(const Scene& s, const std::vector<glm::vec2>& starts) {
  for (std::size_t i = 0; i < s.agents.size(); ++i) {
    const int limit = 2 * free_walk_steps(starts[i], s.goals[i]);
    EXPECT_GE(s.arrival[i], 0) << "agent " << i << " never arrived";
    EXPECT_LE(s.arrival[i], limit) << "agent " << i;
  }
}

std::vector<glm::vec2> starts_of(const Scene& s) {
  std::vector<glm::vec2> r;
  for (const OrcaAgent& a : s.agents) r.push_back(a.position);
  return r;
}

// 100 agents on a circle of 15 m, each going to the antipodal point.
Scene circle_scene(int n = 100, float radius = 15) {
  Scene s;
  for (int i = 0; i < n; ++i) {
    const float a = 2 * std::numbers::pi_v<float> * static_cast<float>(i) / static_cast<float>(n);
    const glm::vec2 p = radius * glm::vec2(std::cos(a), std::sin(a));
    s.add(p, -p, 0.3f);
  }
  return s;
}

// ---- Linear programs ----

// The half-plane {v : v·n ≥ c} as an OrcaLine (permitted on the left).
OrcaLine half_plane(glm::vec2 n, float c) {
  n = glm::normalize(n);
  return {n * c, {n.y, -n.x}};
}

TEST(OrcaLinearProgram, FeasibleFindsNearestPoint) {
  // v.x ≤ 1 and v.y ≤ 0.5: from (2, 2), the corner (1, 0.5).
  const std::vector<OrcaLine> lines{half_plane({-1, 0}, -1), half_plane({0, -1}, -0.5f)};
  glm::vec2 v;
  EXPECT_EQ(orca_linear_program2(lines, 5, {2, 2}, false, v), lines.size());
  EXPECT_NEAR(v.x, 1, 1e-5f);
  EXPECT_NEAR(v.y, 0.5f, 1e-5f);
  // A target that meets every line is the answer itself.
  EXPECT_EQ(orca_linear_program2(lines, 5, {-1, -3}, false, v), lines.size());
  EXPECT_FLOAT_EQ(v.x, -1);
  EXPECT_FLOAT_EQ(v.y, -3);
  // With the speed limit: v.y ≥ 1, |v| ≤ 2, nearest (3, 0): (√3, 1).
  const std::vector<OrcaLine> up{half_plane({0, 1}, 1)};
  EXPECT_EQ(orca_linear_program2(up, 2, {3, 0}, false, v), up.size());
  EXPECT_NEAR(v.x, std::sqrt(3.0f), 1e-5f);
  EXPECT_NEAR(v.y, 1, 1e-5f);
}

TEST(OrcaLinearProgram, InfeasibleFallsBackToLeastViolation) {
  // v.x ≥ 1 and v.x ≤ −1 cannot both hold: the 2-D program fails at the second;
  // the 3-D one splits the difference (each broken by 1).
  std::vector<OrcaLine> lines{half_plane({1, 0}, 1), half_plane({-1, 0}, 1)};
  std::vector<OrcaLine> projected;
  glm::vec2 v;
  const std::size_t failed = orca_linear_program2(lines, 2, {0, 0}, false, v);
  EXPECT_EQ(failed, 1u);
  orca_linear_program3(lines, 0, failed, 2, v, projected);
  EXPECT_NEAR(v.x, 0, 1e-5f);
  EXPECT_LE(glm::length(v), 2 + 1e-5f);

  // Four soft lines, x ≥ 1, x ≤ −1, y ≥ 1, y ≤ −3: the least largest violation is 2,
  // at y = −1 (x anywhere in [−1, 1]).
  lines = {half_plane({1, 0}, 1), half_plane({-1, 0}, 1), half_plane({0, 1}, 1), half_plane({0, -1}, 3)};
  const std::size_t f2 = orca_linear_program2(lines, 5, {0, 0}, false, v);
  ASSERT_LT(f2, lines.size());
  orca_linear_program3(lines, 0, f2, 5, v, projected);
  EXPECT_NEAR(v.y, -1, 1e-4f);
  EXPECT_LE(std::fabs(v.x), 1 + 1e-4f);

  // A hard line x ≥ 0.5 first, a soft x ≤ −1 after: the hard one holds exactly.
  lines = {half_plane({1, 0}, 0.5f), half_plane({-1, 0}, 1)};
  const std::size_t f3 = orca_linear_program2(lines, 2, {0, 0}, false, v);
  EXPECT_EQ(f3, 1u);
  orca_linear_program3(lines, 1, f3, 2, v, projected);
  EXPECT_NEAR(v.x, 0.5f, 1e-5f);
}

// ---- Spatial indexes ----

TEST(SpatialGrid, QueriesMatchBruteForce) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-20, 20);
  std::vector<glm::vec2> points;
  // Integer coordinates: many equal distances, so the tie rule is exercised.
  for (int i = 0; i < 500; ++i) points.emplace_back(0.5f * coord(rng), 0.5f * coord(rng));
  for (float cell : {0.3f, 1.0f, 4.0f}) {
    SpatialGrid grid(points, cell);
    ASSERT_EQ(grid.size(), points.size());
    for (int q = 0; q < 200; ++q) {
      const glm::vec2 p(0.25f * coord(rng), 0.25f * coord(rng));
      const float radius = 0.5f + 0.1f * static_cast<float>(q % 40);
      const std::size_t exclude = static_cast<std::size_t>(q) % points.size();
      std::vector<std::pair<float, std::uint32_t>> expected;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::vec2 d = points[i] - p;
        const float d2 = d.x * d.x + d.y * d.y;
        if (d2 < radius * radius) expected.emplace_back(d2, static_cast<std::uint32_t>(i));
      }
      std::sort(expected.begin(), expected.end());
      // for_each_near: every point within radius, once.
      std::vector<std::pair<float, std::uint32_t>> seen;
      grid.for_each_near(p, radius,
                         [&](std::size_t i, float d2) { seen.emplace_back(d2, static_cast<std::uint32_t>(i)); });
      std::sort(seen.begin(), seen.end());
      ASSERT_EQ(seen, expected);
      // nearest: the k nearest, ties by index, without `exclude`.
      std::erase_if(expected, [&](const auto& e) { return e.second == exclude; });
      const std::size_t k = 1 + static_cast<std::size_t>(q) % 12;
      std::vector<GridNeighbour> got(k);
      const std::size_t m = grid.nearest(p, radius, k, exclude, got);
      ASSERT_EQ(m, std::min(k, expected.size()));
      for (std::size_t j = 0; j < m; ++j) {
        EXPECT_EQ(got[j].index, expected[j].second) << "cell " << cell << " query " << q << " rank " << j;
        EXPECT_EQ(got[j].distance_sq, expected[j].first);
      }
    }
  }
}

TEST(SpatialGrid, RebuildDoesNotAllocateOnceWarm) {
  std::vector<glm::vec2> points;
  for (int i = 0; i < 1000; ++i) points.emplace_back(static_cast<float>(i % 37), static_cast<float>(i / 37));
  SpatialGrid grid(points, 1.0f);
  for (glm::vec2& p : points) p += glm::vec2(0.3f, -0.2f);
  const long before = g_allocations.load();
  grid.build(points, 1.0f);
  std::size_t visited = 0;
  grid.for_each_near({10, 10}, 3, [&](std::size_t, float) { ++visited; });
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_GT(visited, 0u);
}

TEST(ObstacleSet, EdgesNearIsASupersetOfTheNearEdges) {
  std::vector<PlanPolygon> polygons{
      {{0, 0}, {10, 0}, {10, 10}, {0, 10}},  // a room, counter-clockwise: solid
      {{3, 3}, {3, 4}, {4.5f, 6}, {4, 3}},   // clockwise
      {{-5, -5}, {20, 17}, {19, 18}},        // long diagonal edges
      {{6, 6}, {8, 6}},                      // a thin wall: both sides
  };
  const ObstacleSet set(polygons, 0.7f);
  ASSERT_EQ(set.edges().size(), 4u + 4u + 3u + 2u);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-8, 25);
  std::vector<std::uint32_t> near;
  for (int q = 0; q < 500; ++q) {
    const glm::vec2 p(u(rng), u(rng));
    const float radius = 0.2f + 0.01f * static_cast<float>(q % 200);
    set.edges_near(p, radius, near);
    ASSERT_TRUE(std::is_sorted(near.begin(), near.end()));
    ASSERT_EQ(std::adjacent_find(near.begin(), near.end()), near.end());
    for (std::size_t e = 0; e < set.edges().size(); ++e) {
      const ObstacleSet::Edge& edge = set.edges()[e];
      if (distance_to_segment(edge.a, edge.b, p) < radius) {
        EXPECT_TRUE(std::binary_search(near.begin(), near.end(), static_cast<std::uint32_t>(e)))
            << "edge " << e << " query " << q;
      }
    }
  }
  // Convexity: every corner of the counter-clockwise square is convex; the
  // clockwise quadrilateral's corner (3, 4) is concave seen from its outside.
  for (std::size_t e = 0; e < 4; ++e) EXPECT_TRUE(set.edges()[e].convex_a);
  EXPECT_FALSE(set.edges()[5].convex_a);  // edge (3,4) → (4.5,6): corner at (3, 4)
}

// ---- The velocity ----

TEST(Orca, UnconstrainedAgentKeepsItsPreferredVelocity) {
  std::vector<OrcaAgent> agents(2);
  agents[0].preferred = {1.2f, 0.3f};
  agents[1].position = {10, 0};  // beyond the neighbour distance
  agents[1].preferred = {3, 0};  // faster than max_speed: capped
  std::vector<glm::vec2> positions{agents[0].position, agents[1].position};
  const SpatialGrid grid(positions, 1.0f);
  const ObstacleSet none;
  OrcaScratch scratch;
  const glm::vec2 v0 = orca_velocity(0, agents, grid, none, OrcaSettings{}, dt, scratch);
  EXPECT_EQ(v0, agents[0].preferred);
  const glm::vec2 v1 = orca_velocity(1, agents, grid, none, OrcaSettings{}, dt, scratch);
  EXPECT_NEAR(v1.x, agents[1].max_speed, 1e-6f);
  EXPECT_EQ(v1.y, 0);
}

// ---- The density filter ----

TEST(DensityFilter, WeidmannFractionIsTheDiagramOverTheFreeSpeed) {
  EXPECT_EQ(weidmann_fraction(0), 1.0f);
  EXPECT_EQ(weidmann_fraction(-1), 1.0f);
  EXPECT_EQ(weidmann_fraction(5.4f), 0.0f);
  EXPECT_EQ(weidmann_fraction(9), 0.0f);
  // Weidmann's v(ρ) / 1.34 m/s at 1, 2 and 4 /m² (docs/crowds.md §3.2).
  EXPECT_NEAR(1.34f * weidmann_fraction(1), 1.34f * (1 - std::exp(-1.913f * (1 - 1 / 5.4f))), 1e-5f);
  EXPECT_NEAR(1.34f * weidmann_fraction(2), 0.606f, 2e-3f);
  EXPECT_NEAR(1.34f * weidmann_fraction(4), 0.157f, 2e-3f);
  for (float rho = 0.1f; rho < 5.4f; rho += 0.1f) EXPECT_LT(weidmann_fraction(rho + 0.1f), weidmann_fraction(rho));
}

// People spread at random at 3 /m² over a 60 m × 10 m floor: the mean local density
// of those well inside, of those along the wall at y = 0 (the disc's part beyond the
// wall not counted), and with those ahead coming the other way (not counted).
TEST(DensityFilter, LocalDensityOfARandomCrowdNearAndAwayFromAWall) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(0, 60), uy(0, 10);
  std::vector<OrcaAgent> agents(1800);
  std::vector<glm::vec2> positions;
  for (OrcaAgent& a : agents) {
    a.position = {ux(rng), uy(rng)};
    a.preferred = {1, 0};
    a.velocity = {0.2f, 0};
    positions.push_back(a.position);
  }
  const SpatialGrid grid(positions, 1.0f);
  const ObstacleSet wall(std::vector<PlanPolygon>{{{-1, 0}, {61, 0}}}, 1.0f);
  OrcaSettings settings;
  std::vector<std::uint32_t> edges;
  EXPECT_EQ(orca_local_density(0, agents, grid, ObstacleSet{}, settings, edges), 0.0f) << "off by default";
  settings.density_radius = 1.0f;
  auto mean = [&](auto&& pick, const ObstacleSet& obstacles) {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < agents.size(); ++i)
      if (pick(agents[i].position)) {
        sum += orca_local_density(i, agents, grid, obstacles, settings, edges);
        ++n;
      }
    EXPECT_GT(n, 20);
    return sum / n;
  };
  auto inside = [](glm::vec2 p) { return p.x > 2 && p.x < 57 && p.y > 2 && p.y < 8; };
  auto by_wall = [](glm::vec2 p) { return p.x > 2 && p.x < 57 && p.y < 0.5f; };
  EXPECT_NEAR(mean(inside, wall), 3.0, 0.3);
  EXPECT_NEAR(mean(by_wall, wall), 3.0, 0.5);
  EXPECT_LT(mean(by_wall, ObstacleSet{}), 2.2) << "without the wall the disc looks half empty";
  // Everyone else coming the other way: nobody to queue behind.
  for (OrcaAgent& a : agents) a.velocity = {-0.5f, 0};
  agents[900].velocity = {0.2f, 0};
  EXPECT_EQ(orca_local_density(900, agents, grid, wall, settings, edges), 0.0f);
  // Standing people count (a queue that has stopped).
  for (OrcaAgent& a : agents) a.velocity = {0, 0};
  EXPECT_NEAR(mean(inside, wall), 3.0, 0.3);
}

TEST(DensityFilter, SlowsAnAgentInACrowdToWeidmannsSpeed) {
  std::vector<OrcaAgent> agents;
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) {
      OrcaAgent a;
      a.position = {0.55f * static_cast<float>(x), 0.55f * static_cast<float>(y)};
      a.preferred = {1.34f, 0};
      a.velocity = {0.3f, 0};
      a.max_speed = 1.34f;
      agents.push_back(a);
    }
  std::vector<glm::vec2> positions;
  for (const OrcaAgent& a : agents) positions.push_back(a.position);
  const SpatialGrid grid(positions, 1.0f);
  OrcaSettings settings;
  settings.density_radius = 1.0f;
  OrcaScratch scratch;
  std::vector<std::uint32_t> edges;
  const std::size_t i = 4 * 9 + 4;
  const float rho = orca_local_density(i, agents, grid, ObstacleSet{}, settings, edges);
  const glm::vec2 v = orca_velocity(i, agents, grid, ObstacleSet{}, settings, dt, scratch);
  EXPECT_LE(glm::length(v), 1.34f * weidmann_fraction(rho) + 1e-4f);
  EXPECT_GT(v.x, 0.0f);
  EXPECT_LT(weidmann_fraction(rho), 0.5f) << "a crowd of 3.3 /m²";
  // Alone, the filter leaves it its free speed.
  const std::vector<OrcaAgent> alone{agents[i]};
  const SpatialGrid one(std::vector<glm::vec2>{agents[i].position}, 1.0f);
  EXPECT_EQ(orca_velocity(0, alone, one, ObstacleSet{}, settings, dt, scratch), agents[i].preferred);
}

TEST(Orca, DoesNotAllocateOnceWarm) {
  Scene s = circle_scene();
  s.set_solids({thick_segment({-3, -1}, {3, 1}, 0.2f)});
  for (int i = 0; i < 100; ++i) s.step();  // into the dense middle
  const long before = g_allocations.load();
  for (int i = 0; i < 10; ++i) s.step();
  EXPECT_EQ(g_allocations.load(), before);
}

TEST(Orca, HeadOnPairPassesWithoutDeadlock) {
  // Exactly symmetric: without the kernel's small keep-right turn the two would
  // brake to a standstill face to face.
  Scene s;
  s.add({-5, 0}, {5, 0});
  s.add({5, 0}, {-5, 0});
  const auto starts = starts_of(s);
  s.run(2 * free_walk_steps(starts[0], s.goals[0]) + 1);
  EXPECT_LE(s.worst_overlap, tolerance);
  expect_arrival_within_twice_free_walk(s, starts);
}

TEST(Orca, GroupsCrossingAtRightAngles) {
  // Two blocks of 16 at 1.2 m, eastwards and northwards through the same square.
  // (People who have arrived stand still and make room only when pushed, so the
  // blocks keep a body's width between neighbours for a latecomer to pass.)
  Scene s;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      const float along = -10 + 1.2f * static_cast<float>(c), across = -1.8f + 1.2f * static_cast<float>(r);
      s.add({along, across}, {along + 20, across});  // eastwards
      s.add({across, along}, {across, along + 20});  // northwards
    }
  const auto starts = starts_of(s);
  s.run(2 * free_walk_steps({0, 0}, {20, 0}) + 1);
  EXPECT_LE(s.worst_overlap, tolerance);
  expect_arrival_within_twice_free_walk(s, starts);
}

TEST(Orca, CircleOfHundredSwapsToAntipodes) {
  Scene s = circle_scene();
  const auto starts = starts_of(s);
  s.run(2 * free_walk_steps(starts[0], s.goals[0]) + 1);
  EXPECT_LE(s.worst_overlap, tolerance);
  expect_arrival_within_twice_free_walk(s, starts);
}

TEST(Orca, TwoWayHallwayOfTwoHundred) {
  // A hallway 104 m long, 3.8 m clear between two walls 0.2 m thick, open at both
  // ends. 100 people in 3 files at 1.5 m (0.5 /m²) enter from each end and walk
  // out of the other, each to its own spot beyond it (so nobody who has arrived
  // stands in anybody's way).
  constexpr float half = 52, spacing = 1.5f;
  FloorPlan plan;
  plan.walls.push_back({"south", {{-half, 0}, {half, 0}}, 0.2f});
  plan.walls.push_back({"north", {{-half, 4}, {half, 4}}, 0.2f});
  Scene s;
  s.set_solids(solid_polygons(plan));
  constexpr float span = spacing * 33, travel = 2 * half + span;
  for (int i = 0; i < 100; ++i) {
    const float x = half - 1 - spacing * static_cast<float>(i / 3), y = 0.5f + 1.5f * static_cast<float>(i % 3);
    s.add({-x, y}, {travel - x, y});
    s.add({x, y}, {x - travel, y});
  }
  const auto starts = starts_of(s);
  s.run(2 * free_walk_steps({0, 0}, {travel, 0}) + 1);
  EXPECT_FALSE(s.inside_solid);
  EXPECT_LE(s.worst_wall, tolerance);
  EXPECT_LE(s.worst_overlap, tolerance);
  expect_arrival_within_twice_free_walk(s, starts);
}

TEST(Orca, WallIsNeverPenetrated) {
  // Straight into a wall, at right angles and at 45°: the agent stops (or slides)
  // in front of it, its body never deeper than 1 cm into the wall.
  for (const glm::vec2 goal : {glm::vec2(10, 0), glm::vec2(10, 10)}) {
    Scene s;
    s.set_solids({thick_segment({5, -8}, {5, 8}, 0.2f)});
    s.add({0, 0}, goal);
    for (int i = 0; i < 400; ++i) s.step();
    EXPECT_FALSE(s.inside_solid);
    EXPECT_LE(s.worst_wall, tolerance);
    EXPECT_GT(s.agents[0].position.x, 4.5f);  // it did reach the wall
  }
  // A wall of no thickness (a polygon of two vertices, solid on both sides), from
  // either side.
  for (const float side : {-1.0f, 1.0f}) {
    Scene s;
    s.set_solids({{{5, -8}, {5, 8}}});
    s.add({5 + 5 * side, 0.3f}, {5 - 5 * side, 0});
    for (int i = 0; i < 400; ++i) s.step();
    EXPECT_LE(s.worst_wall, tolerance);
    EXPECT_EQ(s.agents[0].position.x > 5, side > 0);          // still on its own side
    EXPECT_LT(std::fabs(s.agents[0].position.x - 5), 0.35f);  // against the wall
  }
}

TEST(Orca, SlidesAroundAConvexCornerAndIntoAConcaveOne) {
  {
    // Past the corner (2, 1) of a box, passing 0.05 m too close if unsteered.
    Scene s;
    s.set_solids({{{2, -1}, {4, -1}, {4, 1}, {2, 1}}});
    s.add({0, 1.2f}, {6, 1.2f});
    s.run(400);
    EXPECT_FALSE(s.inside_solid);
    EXPECT_LE(s.worst_wall, tolerance);
    EXPECT_TRUE(s.all_arrived());
  }
  {
    // Inside a room (clockwise outline) along the south wall, and diagonally, into
    // the south-east corner, with goals beyond it.
    Scene s;
    s.set_solids({{{0, 0}, {0, 10}, {10, 10}, {10, 0}}});
    s.add({5, 0.4f}, {13, 0.4f});
    s.add({4, 4}, {14, -6});
    for (int i = 0; i < 400; ++i) s.step();
    EXPECT_FALSE(s.inside_solid);
    EXPECT_LE(s.worst_wall, tolerance);
    EXPECT_LE(s.worst_overlap, tolerance);
    for (const OrcaAgent& a : s.agents) {  // both got into the corner
      EXPECT_GT(a.position.x, 9.0f);
      EXPECT_LT(a.position.y, 1.5f);
    }
  }
}

TEST(Orca, AgentsStayInsideAClockwiseBoundary) {
  // 20 people in a 6 m × 6 m room, each heading for a point outside it.
  Scene s;
  s.set_solids({{{0, 0}, {0, 6}, {6, 6}, {6, 0}}});
  for (int i = 0; i < 20; ++i) {
    const float a = 2 * std::numbers::pi_v<float> * static_cast<float>(i) / 20;
    s.add({1 + static_cast<float>(i % 5), 1.5f + static_cast<float>(i / 5)},
          glm::vec2(3, 3) + 10.0f * glm::vec2(std::cos(a), std::sin(a)));
  }
  for (int i = 0; i < 300; ++i) s.step();
  EXPECT_FALSE(s.inside_solid);
  EXPECT_LE(s.worst_wall, tolerance);
  EXPECT_LE(s.worst_overlap, tolerance);
  for (const OrcaAgent& a : s.agents) EXPECT_TRUE(contains(s.solids[0], a.position));
}

TEST(Orca, SameResultOnOneAndTwoThreads) {
  ecs::ThreadPool one(1);
  ecs::ThreadPool two(2);
  Scene a = circle_scene(), b = circle_scene();
  for (int i = 0; i < 200; ++i) {
    a.step(&one);
    b.step(&two);
    ASSERT_EQ(std::memcmp(a.out.data(), b.out.data(), a.out.size() * sizeof(glm::vec2)), 0) << "step " << i;
  }
}

}  // namespace
