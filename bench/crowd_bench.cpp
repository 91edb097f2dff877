// The whole crowd tick: full humans on the evacuation plan (data/scenes/evacuation.json),
// every crowd system per tick — events, navigation, avoidance, realising the velocity,
// the walk machine, the skeleton, sensing, exits and the measurements; no rendering.
// For more people than the building holds, the plan is repeated side by side (a
// campus of identical buildings, each with its own people, fire and exits), each
// building's regions scaled to the count. Everyone sets off at once (no
// pre-movement), and timing starts 3 s in, with the crowd on its way.
//
//   BM_Crowd/<people>/<threads>   wall-clock time per tick; counters: us_per_person
//   and one <system>_ms per crowd system (the scheduler's mean over the timed ticks)
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "io/scene.hpp"
#include "systems/crowd/run.hpp"

using namespace simhuman;

namespace {

// The plan of `base` repeated k × k times, 2 m apart, every name suffixed by its copy.
FloorPlan campus(const FloorPlan& base, int k, int people) {
  glm::vec2 lo(1e9f), hi(-1e9f);
  for (const PlanPolygon& f : base.floor)
    for (glm::vec2 p : f) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
  const glm::vec2 step = hi - lo + glm::vec2(2.0f);
  int base_people = 0;
  for (const PlanRegion& r : base.regions) base_people += region_people(r);
  FloorPlan out;
  for (int i = 0; i < k * k; ++i) {
    const glm::vec2 d(static_cast<float>(i % k) * step.x, static_cast<float>(i / k) * step.y);
    std::string sfx = std::to_string(i);
    sfx.insert(sfx.begin(), '#');  // not "#" + ...: GCC 12's false -Wrestrict
    auto moved = [&](PlanPolygon p) {
      for (glm::vec2& q : p) q += d;
      return p;
    };
    for (const PlanPolygon& f : base.floor) out.floor.push_back(moved(f));
    for (PlanWall w : base.walls) {
      w.points = moved(w.points);
      out.walls.push_back(w);
    }
    for (PlanObstacle o : base.obstacles) {
      o.polygon = moved(o.polygon);
      out.obstacles.push_back(o);
    }
    for (PlanDoor x : base.doors) {
      x.a += d, x.b += d, x.name += sfx;
      out.doors.push_back(x);
    }
    for (PlanExit x : base.exits) {
      x.a += d, x.b += d, x.name += sfx;
      out.exits.push_back(x);
    }
    for (PlanGoal g : base.goals) {
      g.waypoints = moved(g.waypoints);
      g.name += sfx;
      if (!g.exit.empty()) g.exit += sfx;
      out.goals.push_back(g);
    }
    for (PlanRegion r : base.regions) {
      r.polygon = moved(r.polygon);
      r.name += sfx;
      if (!r.goal.empty()) r.goal += sfx;
      r.count = static_cast<int>(std::lround(static_cast<double>(region_people(r)) * people / (k * k * base_people)));
      r.density = 0;
      r.premovement_min = r.premovement_max = 0;
      out.regions.push_back(r);
    }
    for (PlanEvent e : base.events) {
      e.position += d;
      if (!e.target.empty()) e.target += sfx;
      out.events.push_back(e);
    }
  }
  return out;
}

void BM_Crowd(benchmark::State& state) {
  const int people = static_cast<int>(state.range(0));
  io::Scene scene = io::read_scene(std::filesystem::path(SIMHUMAN_BENCH_DATA_DIR) / "scenes" / "evacuation.json");
  int base = 0;
  for (const PlanRegion& r : scene.plan.regions) base += region_people(r);
  // About 250 people per building: the scene's own crowd at most.
  const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(people / std::min(250.0, 1.0 * base)))));
  scene.plan = campus(scene.plan, k, people);
  scene.plan.areas.clear();  // the measuring areas are the scene's, for one building
  scene.plan.lines.clear();
  crowd::CrowdRunOptions o;
  o.threads = static_cast<unsigned>(state.range(1));
  crowd::CrowdRun run(scene, o);
  for (int i = 0; i < 180; ++i) run.step();  // 3 s: everyone under way
  run.app().scheduler().reset_timings();
  for (auto _ : state) run.step();
  const auto& s = run.app().scheduler();
  state.counters["people"] = static_cast<double>(run.people().size());
  double total = 0;
  for (const std::string& name : s.systems()) {
    const double ms = s.stats(name).mean_us() / 1000.0;
    total += ms;
    if (ms > 0.005) state.counters[name + "_ms"] = ms;
  }
  state.counters["systems_ms"] = total;
  state.counters["us_per_person"] = 1000.0 * total / static_cast<double>(run.people().size());
}

}  // namespace

BENCHMARK(BM_Crowd)->ArgsProduct({{1000, 10000}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
