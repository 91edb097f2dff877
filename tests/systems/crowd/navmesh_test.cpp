// Tests for systems/crowd/navmesh.hpp on real geometry: a straight corridor, the
// L-shaped corner of RiMEA test 6, rooms joined by doors that close and open, a
// fire blocking one of two routes, an obstacle walked around, the clearance of every
// path point from every solid polygon, unreachable goals, exits, determinism, and
// two NavQuery objects on two threads at once.
#include "systems/crowd/navmesh.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

using namespace simhuman;
using namespace simhuman::crowd;

namespace {

constexpr float kRadius = 0.25f;  // the default agent radius, m
constexpr float kCell = 0.05f;    // the default cell size, m

PlanPolygon rect(float x0, float z0, float x1, float z1) { return {{x0, z0}, {x1, z0}, {x1, z1}, {x0, z1}}; }

// A wall along x = `x` from z0 to z1 whose thick rectangle ends exactly at z0 and
// z1 (thick_segment adds half the thickness at each end).
PlanWall wall_x(float x, float z0, float z1, float thickness = 0.2f) {
  const float h = 0.5f * thickness;
  return PlanWall{"", {{x, z0 + h}, {x, z1 - h}}, thickness};
}

// Signed distance from q to a polygon's outline: negative inside.
float signed_distance(const PlanPolygon& poly, glm::vec2 q) {
  float d = 1e30f;
  for (std::size_t i = 0; i < poly.size(); ++i)
    d = std::min(d, distance_to_segment(poly[i], poly[(i + 1) % poly.size()], q));
  return contains(poly, q) ? -d : d;
}

// Every point of the path every 2 cm.
std::vector<glm::vec2> samples(const Path& p) {
  std::vector<glm::vec2> out;
  for (std::size_t i = 1; i < p.corners.size(); ++i) {
    const glm::vec2 a = p.corners[i - 1], b = p.corners[i];
    const int n = std::max(1, static_cast<int>(std::ceil(glm::distance(a, b) / 0.02f)));
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (static_cast<float>(k) / static_cast<float>(n)));
  }
  out.push_back(p.corners.back());
  return out;
}

// The least clearance of a path from the plan's solid polygons (as the plan says
// its doors are, or with `solids` given) and from the edge of its (one-polygon) floor.
float clearance(const FloorPlan& plan, const Path& p, const std::vector<PlanPolygon>& solids) {
  float least = 1e30f;
  for (const glm::vec2 q : samples(p)) {
    for (const PlanPolygon& s : solids) least = std::min(least, signed_distance(s, q));
    least = std::min(least, -signed_distance(plan.floor.at(0), q));
  }
  return least;
}
float clearance(const FloorPlan& plan, const Path& p) { return clearance(plan, p, solid_polygons(plan)); }

FloorPlan corridor() {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 20, 2)};
  return plan;
}

// RiMEA test 6: the L-shaped corner turning left, legs 2 m wide.
FloorPlan rimea6() {
  FloorPlan plan;
  plan.floor = {{{0, 0}, {12, 0}, {12, 12}, {10, 12}, {10, 2}, {0, 2}}};
  return plan;
}

// Two 5 m × 5 m rooms side by side (x 0..5 and 5..10), the wall between them at
// x = 5 with a 1 m door at z 1..2 and, when `second`, another at z 3.5..4.5.
FloorPlan two_rooms(bool second, float width = 1.0f) {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 10, 5)};
  if (second) {
    plan.walls = {wall_x(5, 0, 1), wall_x(5, 1 + width, 3.5f), wall_x(5, 3.5f + width, 5)};
    plan.doors = {PlanDoor{"near", {5, 1}, {5, 1 + width}, true}, PlanDoor{"far", {5, 3.5f}, {5, 3.5f + width}, true}};
  } else {
    plan.walls = {wall_x(5, 0, 1), wall_x(5, 1 + width, 5)};
    plan.doors = {PlanDoor{"door", {5, 1}, {5, 1 + width}, true}};
  }
  return plan;
}

// A 12 m × 8 m room with an 8 m × 4 m block in the middle: two equal routes from
// the left end to the right end, below (z < 2) and above (z > 6) the block.
FloorPlan ring() {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 12, 8)};
  plan.obstacles = {PlanObstacle{"block", rect(2, 2, 10, 6)}};
  return plan;
}

}  // namespace

TEST(NavMesh, StraightCorridorIsAStraightLine) {
  NavMesh mesh(corridor());
  NavQuery q(mesh);
  const auto p = q.find_path({1, 1}, {19, 1});
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->reached);
  ASSERT_EQ(p->corners.size(), 2u);
  EXPECT_NEAR(p->corners.front().x, 1, 1e-3);
  EXPECT_NEAR(p->corners.back().x, 19, 1e-3);
  EXPECT_NEAR(p->length, 18, 1e-3);
  EXPECT_TRUE(p->doors.empty());
  EXPECT_EQ(q.version(), mesh.version());
  EXPECT_EQ(mesh.version(), 1u);
}

TEST(NavMesh, RiMEA6PathTurnsAtTheInnerCornerKeepingTheRadius) {
  const FloorPlan plan = rimea6();
  NavMesh mesh(plan);
  NavQuery q(mesh);
  const glm::vec2 from{1, 1}, to{11, 11}, corner{10, 2};
  const auto p = q.find_path(from, to);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->reached);
  ASSERT_GE(p->corners.size(), 3u);
  // The turns are at the inner corner, none nearer it than the radius (less a cell).
  for (std::size_t i = 1; i + 1 < p->corners.size(); ++i) {
    const float d = glm::distance(p->corners[i], corner);
    EXPECT_GE(d, kRadius - kCell) << "turn " << i;
    EXPECT_LE(d, 0.5f) << "turn " << i;
  }
  // Nothing nearer the walls than the radius (less a cell), nothing outside the L.
  EXPECT_GE(clearance(plan, *p), kRadius - kCell);
  // As long as the shortest way keeping the radius: the tangents from both ends to
  // the disc of radius r about the corner (9.052 m each) and the arc between them
  // (0.351 m). The mesh's polygons cut the arc a little.
  EXPECT_NEAR(p->length, 18.455f, 0.05f);
}

TEST(NavMesh, DoorClosesAndOpens) {
  NavMesh mesh(two_rooms(false));
  NavQuery q(mesh);
  const glm::vec2 from{2, 2.5f}, to{8, 2.5f};
  auto p = q.find_path(from, to);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->reached);
  EXPECT_EQ(p->doors, std::vector<std::size_t>{0});
  // Through the doorway: the path crosses x = 5 between z 1 + r and 2 − r.
  bool crossed = false;
  for (std::size_t i = 1; i < p->corners.size(); ++i) {
    const glm::vec2 a = p->corners[i - 1], b = p->corners[i];
    if ((a.x - 5) * (b.x - 5) <= 0 && a.x != b.x) {
      const float z = a.y + (b.y - a.y) * (5 - a.x) / (b.x - a.x);
      EXPECT_GE(z, 1 + kRadius - kCell);
      EXPECT_LE(z, 2 - kRadius + kCell);
      crossed = true;
    }
  }
  EXPECT_TRUE(crossed);
  const float open_length = p->length;

  const std::uint64_t v1 = mesh.version();
  EXPECT_TRUE(mesh.set_door_open(0, false));
  EXPECT_GT(mesh.version(), v1);
  EXPECT_FALSE(mesh.set_door_open(0, false)) << "no change, no rebuild";
  const std::uint64_t v2 = mesh.version();
  p = q.find_path(from, to);
  ASSERT_TRUE(p);
  EXPECT_FALSE(p->reached);
  EXPECT_EQ(q.version(), v2);
  EXPECT_LT(p->corners.back().x, 5 - kRadius + kCell) << "ends in the first room";
  EXPECT_TRUE(p->doors.empty());

  EXPECT_TRUE(mesh.set_door_open(0, true));
  EXPECT_GT(mesh.version(), v2);
  p = q.find_path(from, to);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->reached);
  EXPECT_FLOAT_EQ(p->length, open_length);
}

TEST(NavMesh, ClosedDoorForcesTheOtherDoor) {
  const FloorPlan plan = two_rooms(true);
  NavMesh mesh(plan);
  NavQuery q(mesh);
  const glm::vec2 from{2, 1.5f}, to{8, 1.5f};
  auto p = q.find_path(from, to);
  ASSERT_TRUE(p && p->reached);
  EXPECT_EQ(p->doors, std::vector<std::size_t>{0});
  const float near = p->length;
  mesh.set_door_open(0, false);
  p = q.find_path(from, to);
  ASSERT_TRUE(p && p->reached);
  EXPECT_EQ(p->doors, std::vector<std::size_t>{1});
  EXPECT_GT(p->length, near + 1);
  // A closed door is solid: the path keeps the radius from it too.
  const auto solids = solid_polygons(plan, [](int kind, std::size_t i) { return kind == 0 && i == 0; });
  EXPECT_GE(clearance(plan, *p, solids), kRadius - kCell);
}

// 1 m and 0.9 m doors, on the 5 cm cell grid and off it.
TEST(NavMesh, NarrowDoorsStayPassable) {
  for (const float width : {1.0f, 0.9f})
    for (const float offset : {0.0f, 0.013f, 0.037f}) {
      FloorPlan plan;
      plan.floor = {rect(0, 0, 10, 5)};
      const float x = 5 + offset, z0 = 1 + offset;
      plan.walls = {wall_x(x, -1, z0), wall_x(x, z0 + width, 6)};
      plan.doors = {PlanDoor{"door", {x, z0}, {x, z0 + width}, true}};
      NavMesh mesh(plan);
      NavQuery q(mesh);
      const auto p = q.find_path({2, 2.5f}, {8, 2.5f});
      ASSERT_TRUE(p) << width;
      EXPECT_TRUE(p->reached) << width << " m door, " << offset << " m off the grid";
      EXPECT_GE(clearance(plan, *p), kRadius - kCell);
    }
}

TEST(NavMesh, FireBlocksOneRouteAndForcesTheOther) {
  const FloorPlan plan = ring();
  NavMesh mesh(plan);
  NavQuery q(mesh);
  const glm::vec2 from{1, 4}, to{11, 4};
  auto p = q.find_path(from, to);
  ASSERT_TRUE(p && p->reached);
  auto below = [](const Path& path) {
    return std::any_of(path.corners.begin(), path.corners.end(), [](glm::vec2 c) { return c.y < 2; });
  };
  // Block whichever side it took with a fire filling that 2 m wide passage.
  const bool was_below = below(*p);
  const BlockedCircle fire{{6, was_below ? 1.0f : 7.0f}, 1.5f};
  EXPECT_TRUE(mesh.set_blocked_circles(std::span(&fire, 1)));
  EXPECT_FALSE(mesh.set_blocked_circles(std::span(&fire, 1))) << "same circles, no rebuild";
  p = q.find_path(from, to);
  ASSERT_TRUE(p && p->reached);
  EXPECT_NE(below(*p), was_below);
  for (const glm::vec2 s : samples(*p)) EXPECT_GE(glm::distance(s, fire.centre), fire.radius + kRadius - kCell);
  EXPECT_GE(clearance(plan, *p), kRadius - kCell);
  // Both sides on fire: no way round.
  const std::vector<BlockedCircle> both{{{6, 1}, 1.5f}, {{6, 7}, 1.5f}};
  mesh.set_blocked_circles(both);
  p = q.find_path(from, to);
  ASSERT_TRUE(p);
  EXPECT_FALSE(p->reached);
  mesh.set_blocked_circles({});
  p = q.find_path(from, to);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->reached);
}

TEST(NavMesh, ObstacleIsWalkedAround) {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 10, 10)};
  plan.obstacles = {PlanObstacle{"table", rect(4, 4, 6, 6)}};
  NavMesh mesh(plan);
  NavQuery q(mesh);
  const auto p = q.find_path({1, 5}, {9, 5});
  ASSERT_TRUE(p && p->reached);
  EXPECT_GE(p->corners.size(), 4u) << "two turns at the table's corners";
  EXPECT_GT(p->length, 8.2f);
  // Around one side: past the two corners at distance r, so about 2 + 2·sqrt(3² + 1²).
  EXPECT_LT(p->length, 2 * std::sqrt(9.0f + 1.3f * 1.3f) + 2.1f);
  EXPECT_GE(clearance(plan, *p), kRadius - kCell);
  EXPECT_FALSE(q.clear_line({1, 5}, {9, 5}));
  EXPECT_TRUE(q.clear_line({1, 1}, {9, 1}));
}

// Diagonal walls, a non-convex obstacle, a near-round one, a 0.9 m door: every
// point of many paths keeps the radius (less a cell) from every solid polygon.
TEST(NavMesh, EveryPathPointKeepsTheRadiusFromSolids) {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 16, 10)};
  plan.walls = {PlanWall{"diagonal", {{1, 7}, {4, 9.5f}}, 0.2f},
                PlanWall{"slant", {{11, 1}, {13, 4}, {15, 4.5f}}, 0.15f}, wall_x(8, 0, 4), wall_x(8, 4.9f, 10)};
  plan.doors = {PlanDoor{"door", {8, 4}, {8, 4.9f}, true}};
  PlanPolygon star;
  for (int i = 0; i < 10; ++i) {
    const float a = 0.6283185f * static_cast<float>(i), r = i % 2 ? 0.5f : 1.2f;
    star.push_back({3.5f + r * std::cos(a), 3.5f + r * std::sin(a)});
  }
  PlanPolygon round;
  for (int i = 0; i < 16; ++i) {
    const float a = 0.3926991f * static_cast<float>(i);
    round.push_back({12 + 0.6f * std::cos(a), 7.5f + 0.6f * std::sin(a)});
  }
  plan.obstacles = {PlanObstacle{"star", star}, PlanObstacle{"pillar", round},
                    PlanObstacle{"L", {{5, 6}, {7, 6}, {7, 6.5f}, {5.5f, 6.5f}, {5.5f, 8}, {5, 8}}}};
  NavMesh mesh(plan);
  NavQuery q(mesh);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(0.3f, 15.7f), uz(0.3f, 9.7f);
  int reached = 0;
  float least = 1e30f;
  for (int i = 0; i < 200; ++i) {
    const auto a = q.nearest({ux(rng), uz(rng)}), b = q.nearest({ux(rng), uz(rng)});
    if (!a || !b) continue;
    const auto p = q.find_path(*a, *b);
    ASSERT_TRUE(p);
    reached += p->reached;
    least = std::min(least, clearance(plan, *p));
  }
  EXPECT_GT(reached, 150);
  EXPECT_GE(least, kRadius - kCell);
  std::cout << "least clearance over the paths: " << least << " m\n";
}

// The exact search against Detour's A* on the same mesh, many random pairs: never
// longer, and every point of its paths on the mesh.
TEST(NavMesh, PathsAreShortestAndOnTheMesh) {
  FloorPlan plan = two_rooms(true);
  plan.obstacles = {PlanObstacle{"table", rect(1.5f, 2, 3.5f, 3)}, PlanObstacle{"desk", rect(6.5f, 1.5f, 7, 4)},
                    PlanObstacle{"bin", {{8.5f, 3.5f}, {9, 3.8f}, {8.6f, 4.2f}}}};
  NavMeshSettings detour;
  detour.exact_paths = false;
  NavMesh exact_mesh(plan), detour_mesh(plan, detour);
  NavQuery exact(exact_mesh), other(detour_mesh);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ux(0, 10), uz(0, 5);
  int shorter = 0, pairs = 0;
  for (int i = 0; i < 300; ++i) {
    const auto a = exact.nearest({ux(rng), uz(rng)}), b = exact.nearest({ux(rng), uz(rng)});
    if (!a || !b) continue;
    const auto p = exact.find_path(*a, *b), d = other.find_path(*a, *b);
    ASSERT_TRUE(p && d);
    ASSERT_TRUE(p->reached && d->reached);
    ++pairs;
    EXPECT_LE(p->length, d->length + 1e-3f) << "pair " << i;
    shorter += p->length < d->length - 0.01f;
    for (const glm::vec2 q : samples(*p)) {
      const auto on = exact.nearest(q);
      ASSERT_TRUE(on);
      EXPECT_LT(glm::distance(*on, q), 1e-3f) << "pair " << i << " leaves the mesh at " << q.x << ", " << q.y;
    }
  }
  EXPECT_GT(pairs, 250);
  std::cout << shorter << " of " << pairs << " paths over 1 cm shorter than Detour's\n";
}

// Against the true shortest paths: Dijkstra over the visibility graph of the mesh's
// boundary vertices (visible: every 2 cm of the segment on the mesh). A taut path
// turns only at those vertices, so this is exact up to the sampling.
TEST(NavMesh, PathsMatchTheVisibilityGraph) {
  FloorPlan plan = two_rooms(true);
  plan.obstacles = {PlanObstacle{"table", rect(1.5f, 2, 3.5f, 3)},
                    PlanObstacle{"bin", {{8.5f, 3.5f}, {9, 3.8f}, {8.6f, 4.2f}}}};
  NavMesh mesh(plan);
  NavQuery q(mesh);
  // Boundary edges are those of one polygon only.
  std::map<std::pair<std::pair<float, float>, std::pair<float, float>>, int> edges;
  for (const PlanPolygon& p : mesh.polygons())
    for (std::size_t i = 0; i < p.size(); ++i) {
      auto a = std::pair(p[i].x, p[i].y), b = std::pair(p[(i + 1) % p.size()].x, p[(i + 1) % p.size()].y);
      ++edges[a < b ? std::pair(a, b) : std::pair(b, a)];
    }
  std::set<std::pair<float, float>> corners;
  for (const auto& [e, n] : edges)
    if (n == 1) corners.insert(e.first), corners.insert(e.second);
  std::vector<glm::vec2> v;
  for (const auto& [x, z] : corners) v.emplace_back(x, z);
  auto visible = [&](glm::vec2 a, glm::vec2 b) {
    const int n = std::max(2, static_cast<int>(glm::distance(a, b) / 0.02f));
    for (int i = 1; i < n; ++i) {
      const glm::vec2 s = a + (b - a) * (static_cast<float>(i) / static_cast<float>(n));
      const auto on = q.nearest(s);
      if (!on || glm::distance(*on, s) > 1e-3f) return false;
    }
    return true;
  };
  const std::size_t nv = v.size();
  std::vector<std::vector<float>> w(nv + 2, std::vector<float>(nv + 2, -1));
  for (std::size_t i = 0; i < nv; ++i)
    for (std::size_t j = i + 1; j < nv; ++j)
      if (visible(v[i], v[j])) w[i][j] = w[j][i] = glm::distance(v[i], v[j]);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> ux(0, 10), uz(0, 5);
  float worst = 0;
  for (int t = 0; t < 40; ++t) {
    const auto a = q.nearest({ux(rng), uz(rng)}), b = q.nearest({ux(rng), uz(rng)});
    if (!a || !b) continue;
    const auto p = q.find_path(*a, *b);
    ASSERT_TRUE(p && p->reached);
    // Start and goal join the graph as nodes nv and nv + 1.
    std::vector<glm::vec2> pts = v;
    pts.push_back(*a);
    pts.push_back(*b);
    for (std::size_t i = 0; i < nv + 2; ++i) {
      w[i][nv] = w[nv][i] = i == nv ? 0 : visible(pts[i], *a) ? glm::distance(pts[i], *a) : -1;
      w[i][nv + 1] = w[nv + 1][i] = i == nv + 1 ? 0 : visible(pts[i], *b) ? glm::distance(pts[i], *b) : -1;
    }
    std::vector<float> dist(nv + 2, 1e30f);
    std::vector<bool> done(nv + 2, false);
    dist[nv] = 0;
    for (std::size_t step = 0; step < nv + 2; ++step) {
      std::size_t u = nv + 2;
      for (std::size_t i = 0; i < nv + 2; ++i)
        if (!done[i] && (u == nv + 2 || dist[i] < dist[u])) u = i;
      done[u] = true;
      for (std::size_t i = 0; i < nv + 2; ++i)
        if (w[u][i] >= 0) dist[i] = std::min(dist[i], dist[u] + w[u][i]);
    }
    EXPECT_NEAR(p->length, dist[nv + 1], 2e-3f) << "pair " << t;
    worst = std::max(worst, std::abs(p->length - dist[nv + 1]));
  }
  std::cout << nv << " boundary vertices; worst difference " << worst << " m\n";
}

// Just below a table's left end, for the door above: round the near (left) end.
TEST(NavMesh, TableIsPassedOnTheNearSide) {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 5, 11.5f)};
  plan.walls = {PlanWall{"", {{0.1f, 8.5f}, {1.9f, 8.5f}}, 0.2f}, PlanWall{"", {{3.1f, 8.5f}, {4.9f, 8.5f}}, 0.2f}};
  plan.doors = {PlanDoor{"door", {2, 8.5f}, {3, 8.5f}, true}};
  plan.obstacles = {PlanObstacle{"table", rect(1.5f, 3, 3.5f, 4)}};
  NavMesh mesh(plan);
  NavQuery q(mesh);
  const auto p = q.find_path({1.8f, 2.75f}, {2.5f, 10});
  ASSERT_TRUE(p && p->reached);
  EXPECT_EQ(p->doors, std::vector<std::size_t>{0});
  for (const glm::vec2 c : p->corners)
    if (c.y > 2.8f && c.y < 4.2f) {
      EXPECT_LT(c.x, 2.5f) << "a turn right of the table's middle";
    }
  EXPECT_GE(clearance(plan, *p), kRadius - kCell);
}

TEST(NavMesh, UnreachableAndOffMeshAreResults) {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 10, 5)};
  plan.walls = {wall_x(5, -1, 6)};  // no door
  NavMesh mesh(plan);
  NavQuery q(mesh);
  const auto p = q.find_path({2, 2.5f}, {8, 2.5f});
  ASSERT_TRUE(p);
  EXPECT_FALSE(p->reached);
  // It ends at the reachable point nearest the goal: against the wall, r from it.
  EXPECT_NEAR(p->corners.back().x, 4.9f - kRadius, kCell);
  EXPECT_NEAR(p->corners.back().y, 2.5f, kCell);
  EXPECT_FALSE(q.find_path({2, 2.5f}, {30, 2.5f})) << "goal far off the mesh";
  EXPECT_FALSE(q.find_path({-5, 2.5f}, {2, 2.5f})) << "start far off the mesh";
  EXPECT_FALSE(q.nearest({20, 20}));
  // A point in the clearance band moves onto the mesh, radius from the wall.
  const auto n = q.nearest({0.05f, 2.5f});
  ASSERT_TRUE(n);
  EXPECT_NEAR(n->x, kRadius, kCell);
  EXPECT_FALSE(q.clear_line({2, 2.5f}, {8, 2.5f}));
}

TEST(NavMesh, NearestExit) {
  FloorPlan plan;
  plan.floor = {rect(0, 0, 10, 10)};
  plan.exits = {PlanExit{"west", {0, 4}, {0, 5}, true}, PlanExit{"east", {10, 4}, {10, 5}, true}};
  NavMesh mesh(plan);
  NavQuery q(mesh);
  auto e = q.path_to_nearest_exit({3, 5});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->exit, 0u);
  EXPECT_TRUE(e->path.reached);
  EXPECT_LT(glm::distance(e->path.corners.back(), glm::vec2(0, 4.5f)), kRadius + 2 * kCell);
  const std::size_t east = 1;
  e = q.path_to_nearest_exit({3, 5}, std::span(&east, 1));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->exit, 1u);
  // The same way find_path gives to that exit.
  const auto direct = q.find_path({3, 5}, {10, 4.5f});
  ASSERT_TRUE(direct);
  EXPECT_NEAR(e->path.length, direct->length, 1e-4f);
  // Halfway between them: a tie, to the lower index.
  e = q.path_to_nearest_exit({5, 4.5f});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->exit, 0u);
  mesh.set_exit_open(0, false);
  e = q.path_to_nearest_exit({3, 5});
  ASSERT_TRUE(e);
  EXPECT_EQ(e->exit, 1u);
  mesh.set_exit_open(1, false);
  EXPECT_FALSE(q.path_to_nearest_exit({3, 5}));
  EXPECT_THROW(q.path_to_nearest_exit({3, 5}, std::vector<std::size_t>{2}), NavMeshError);
}

TEST(NavMesh, SamePlanSamePath) {
  const FloorPlan plan = two_rooms(true);
  NavMesh a(plan), b(plan);
  NavQuery qa(a), qb(b);
  EXPECT_EQ(a.stats().polygons, b.stats().polygons);
  EXPECT_EQ(a.stats().vertices, b.stats().vertices);
  for (const glm::vec2 to : {glm::vec2(8, 1.5f), glm::vec2(9, 4.5f), glm::vec2(0.5f, 4.5f)}) {
    const auto pa = qa.find_path({1, 1}, to), pb = qb.find_path({1, 1}, to);
    ASSERT_TRUE(pa && pb);
    EXPECT_EQ(pa->corners, pb->corners);
    EXPECT_EQ(pa->length, pb->length);
  }
}

TEST(NavMesh, QueryOutlivesItsMesh) {
  std::optional<NavQuery> q;
  {
    NavMesh mesh(corridor());
    q.emplace(mesh);
    ASSERT_TRUE(q->find_path({1, 1}, {5, 1}));
  }
  const auto p = q->find_path({1, 1}, {19, 1});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->length, 18, 1e-3);
}

TEST(NavMesh, BadPlansThrowClearErrors) {
  auto message = [](const FloorPlan& plan, const NavMeshSettings& s = {}) {
    try {
      NavMesh mesh(plan, s);
    } catch (const NavMeshError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(FloorPlan{}).find("no walkable floor"), std::string::npos) << message(FloorPlan{});
  FloorPlan thin;
  thin.floor = {rect(0, 0, 10, 0.4f)};  // narrower than two radii
  EXPECT_NE(message(thin).find("nothing is walkable"), std::string::npos) << message(thin);
  FloorPlan bowtie;
  bowtie.floor = {{{0, 0}, {6, 0}, {1, 4}, {5, 5}}};  // crosses itself
  EXPECT_NE(message(bowtie).find("not a simple polygon"), std::string::npos) << message(bowtie);
  NavMeshSettings bad;
  bad.cell_size = 0;
  EXPECT_NE(message(corridor(), bad).find("cell_size"), std::string::npos);
  NavMesh mesh(corridor());
  EXPECT_THROW(mesh.set_door_open(0, false), NavMeshError);
  EXPECT_THROW(mesh.set_state(NavState{{true}, {}, {}}), NavMeshError);
}

// Two threads, each with its own NavQuery on one NavMesh, at once: the same answers
// as one thread gives.
TEST(NavMesh, TwoQueriesOnTwoThreads) {
  const FloorPlan plan = two_rooms(true);
  const NavMesh mesh(plan);
  std::vector<std::pair<glm::vec2, glm::vec2>> pairs;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(0.4f, 9.6f), uz(0.4f, 4.6f);
  for (int i = 0; i < 200; ++i) pairs.push_back({{ux(rng), uz(rng)}, {ux(rng), uz(rng)}});
  auto run = [&](std::vector<std::optional<Path>>& out) {
    NavQuery q(mesh);
    for (const auto& [a, b] : pairs) out.push_back(q.find_path(a, b));
  };
  std::vector<std::optional<Path>> expected, r1, r2;
  run(expected);
  std::thread t1(run, std::ref(r1)), t2(run, std::ref(r2));
  t1.join();
  t2.join();
  ASSERT_EQ(r1.size(), expected.size());
  ASSERT_EQ(r2.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(r1[i].has_value(), expected[i].has_value());
    ASSERT_EQ(r2[i].has_value(), expected[i].has_value());
    if (!expected[i]) continue;
    EXPECT_EQ(r1[i]->corners, expected[i]->corners);
    EXPECT_EQ(r2[i]->corners, expected[i]->corners);
  }
}

// One thread opens and closes a door while another plans through the two doors:
// every answer is whole, from one mesh or the next (door 0 open: through it; closed:
// through door 1).
TEST(NavMesh, QueriesWhileTheDoorTogglesOnAnotherThread) {
  NavMesh mesh(two_rooms(true));
  std::atomic<bool> done{false};
  std::atomic<int> answers{0};
  std::thread planner([&] {
    NavQuery q(mesh);
    while (!done.load()) {
      const auto p = q.find_path({2, 1.5f}, {8, 1.5f});
      ASSERT_TRUE(p && p->reached);
      ASSERT_EQ(p->doors.size(), 1u);
      ++answers;
    }
  });
  for (int i = 0; i < 20; ++i) mesh.set_door_open(0, i % 2 == 1);
  done = true;
  planner.join();
  EXPECT_GT(answers.load(), 0);
  EXPECT_EQ(mesh.version(), 21u);
}
