// Navigation mesh benchmark on a 30 m × 20 m office floor: a 3 m corridor along its
// length, six 5 m rooms on each side with a 1 m door onto it and a table in each,
// four 1 m exits (the corridor's ends, one in each long outer wall).
//
//   BM_NavMeshBuild              the NavMesh constructor: rasterising and the whole build (ms)
//   BM_NavMeshRebuild            one door closed or opened: the rebuild from the cached cells (ms)
//   BM_NavMeshFire               the blocked circle grows by 5 cm: a rebuild (ms)
//   BM_NavFindPath/<queries>        find_path between random walkable points (counter time_per_query)
//   BM_NavFindPathDetour/<queries>  the same with exact_paths off: Detour's A* and string pulling
//   BM_NavNearestExit/<queries>     path_to_nearest_exit from random points, four exits (time_per_query)
//
//   build/bench/simhuman-bench --benchmark_filter=Nav
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "systems/crowd/navmesh.hpp"

namespace {

using namespace simhuman;
using namespace simhuman::crowd;

constexpr float kWall = 0.2f;  // m, wall thickness

// Walls along z = `z` from x0 to x1 with 1 m gaps centred at `doors` (x); each piece
// ends half a thickness short so its rectangle stops at the gap's edge.
void wall_along_x(FloorPlan& plan, float z, float x0, float x1, const std::vector<float>& doors) {
  float from = x0;
  const float h = 0.5f * kWall;
  for (const float d : doors) {
    plan.walls.push_back(PlanWall{"", {{from + h, z}, {d - 0.5f - h, z}}, kWall});
    plan.doors.push_back(PlanDoor{"", {d - 0.5f, z}, {d + 0.5f, z}, true});
    from = d + 0.5f;
  }
  plan.walls.push_back(PlanWall{"", {{from + h, z}, {x1 - h, z}}, kWall});
}

FloorPlan office() {
  FloorPlan plan;
  plan.floor = {{{0, 0}, {30, 0}, {30, 20}, {0, 20}}};
  const std::vector<float> doors{2.5f, 7.5f, 12.5f, 17.5f, 22.5f, 27.5f};
  wall_along_x(plan, 8.5f, 0, 30, doors);
  wall_along_x(plan, 11.5f, 0, 30, doors);
  for (float x = 5; x < 30; x += 5) {
    plan.walls.push_back(PlanWall{"", {{x, 0}, {x, 8.5f}}, kWall});
    plan.walls.push_back(PlanWall{"", {{x, 11.5f}, {x, 20}}, kWall});
  }
  for (float x = 1.5f; x < 30; x += 5) {
    plan.obstacles.push_back(PlanObstacle{"", {{x, 3}, {x + 2, 3}, {x + 2, 4}, {x, 4}}});
    plan.obstacles.push_back(PlanObstacle{"", {{x, 16}, {x + 2, 16}, {x + 2, 17}, {x, 17}}});
  }
  plan.exits = {PlanExit{"west", {0, 9.5f}, {0, 10.5f}, true}, PlanExit{"east", {30, 9.5f}, {30, 10.5f}, true},
                PlanExit{"south", {2, 0}, {3, 0}, true}, PlanExit{"north", {27, 20}, {28, 20}, true}};
  return plan;
}

// Walkable points spread over the floor (fixed seed).
std::vector<glm::vec2> walkable_points(NavQuery& q, int n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> ux(0, 30), uz(0, 20);
  std::vector<glm::vec2> out;
  while (static_cast<int>(out.size()) < n)
    if (const auto p = q.nearest({ux(rng), uz(rng)})) out.push_back(*p);
  return out;
}

void BM_NavMeshBuild(benchmark::State& state) {
  const FloorPlan plan = office();
  int polygons = 0;
  for (auto _ : state) {
    NavMesh mesh(plan);
    polygons = mesh.stats().polygons;
    benchmark::DoNotOptimize(polygons);
  }
  state.counters["polygons"] = polygons;
}
BENCHMARK(BM_NavMeshBuild)->Unit(benchmark::kMillisecond);

void BM_NavMeshRebuild(benchmark::State& state) {
  NavMesh mesh(office());
  bool open = false;
  for (auto _ : state) {
    mesh.set_door_open(3, open);
    open = !open;
  }
}
BENCHMARK(BM_NavMeshRebuild)->Unit(benchmark::kMillisecond);

void BM_NavMeshFire(benchmark::State& state) {
  NavMesh mesh(office());
  BlockedCircle fire{{15, 10}, 0.5f};
  for (auto _ : state) {
    fire.radius = fire.radius > 3 ? 0.5f : fire.radius + 0.05f;
    mesh.set_blocked_circles(std::span(&fire, 1));
  }
}
BENCHMARK(BM_NavMeshFire)->Unit(benchmark::kMillisecond);

void find_paths(benchmark::State& state, bool exact) {
  const int queries = static_cast<int>(state.range(0));
  NavMeshSettings settings;
  settings.exact_paths = exact;
  const NavMesh mesh(office(), settings);
  NavQuery q(mesh);
  const std::vector<glm::vec2> pts = walkable_points(q, queries + 1);
  double length = 0;
  for (auto _ : state)
    for (int i = 0; i < queries; ++i) {
      const auto p = q.find_path(pts[static_cast<std::size_t>(i)], pts[static_cast<std::size_t>(i + 1)]);
      length += p ? p->length : 0;
    }
  benchmark::DoNotOptimize(length);
  state.counters["time_per_query"] = benchmark::Counter(queries, benchmark::Counter::kIsIterationInvariantRate |
                                                                     benchmark::Counter::kInvert);
}
void BM_NavFindPath(benchmark::State& state) { find_paths(state, true); }
void BM_NavFindPathDetour(benchmark::State& state) { find_paths(state, false); }
BENCHMARK(BM_NavFindPath)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NavFindPathDetour)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_NavNearestExit(benchmark::State& state) {
  const int queries = static_cast<int>(state.range(0));
  const NavMesh mesh(office());
  NavQuery q(mesh);
  const std::vector<glm::vec2> pts = walkable_points(q, queries);
  std::size_t exits = 0;
  for (auto _ : state)
    for (const glm::vec2 p : pts)
      if (const auto e = q.path_to_nearest_exit(p)) exits += e->exit;
  benchmark::DoNotOptimize(exits);
  state.counters["time_per_query"] = benchmark::Counter(queries, benchmark::Counter::kIsIterationInvariantRate |
                                                                     benchmark::Counter::kInvert);
}
BENCHMARK(BM_NavNearestExit)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
