// Crowd avoidance benchmark: one ORCA step (systems/crowd/orca.hpp) for every agent,
// the grid build included, on a dense scene: agents 1 m apart on a jittered lattice
// filling a disc (1 person/m²), each walking to the point opposite through the
// centre, so every flow crosses every other. The scene is first walked halfway to
// the centre (the flows are then meeting; a tenth to a third of the agents are in
// the dense case), and the timed step repeats on that snapshot.
// BM_Orca/<agents>/<threads>; counters: ns_per_agent, wall-clock time per
// agent-step; core_ns_per_agent, the same times the threads; dense_share, the
// agents whose 2-D program is infeasible. The target is ≤ 1 µs per agent-step per
// core (RVO2: 1.7–3.0 µs on one core of a 2-core VM, docs/crowds.md §3.5). On a shared
// machine wall-clock time includes waiting for a core: compare CPU time for one
// thread.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include "ecs/thread_pool.hpp"
#include "systems/crowd/orca.hpp"

using namespace simhuman;
using namespace simhuman::crowd;

namespace {

constexpr float dt = 0.05f;

struct CrowdScene {
  std::vector<OrcaAgent> agents;
  std::vector<glm::vec2> goals;

  explicit CrowdScene(std::int64_t n) {
    // A lattice 1 m apart over a disc of n m², each point nudged by a fixed
    // pseudo-random jitter (so rows and columns do not line up exactly).
    const float radius = std::sqrt(static_cast<float>(n) / 3.14159265f);
    const int side = static_cast<int>(std::ceil(radius)) + 1;
    std::uint32_t h = 12345;
    auto jitter = [&h] {
      h = h * 1664525u + 1013904223u;
      return (static_cast<float>(h >> 8) / 16777216.0f - 0.5f) * 0.3f;
    };
    for (int y = -side; y <= side && static_cast<std::int64_t>(agents.size()) < n; ++y)
      for (int x = -side; x <= side && static_cast<std::int64_t>(agents.size()) < n; ++x) {
        const glm::vec2 p(static_cast<float>(x) + jitter(), static_cast<float>(y) + jitter());
        if (glm::length(p) > radius) continue;
        OrcaAgent a;
        a.position = p;
        a.radius = 0.25f;
        a.max_speed = 1.6f;
        agents.push_back(a);
        goals.push_back(-p);
      }
  }
  void prefer() {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const glm::vec2 d = goals[i] - agents[i].position;
      const float len = glm::length(d);
      agents[i].preferred = len > 1e-6f ? d / len * std::min(1.34f, len) : glm::vec2(0.0f);
    }
  }
};

// The scene of n agents walked halfway to the centre (kept, so the 1- and 2-thread
// runs time the same snapshot, and it is walked once).
const CrowdScene& walked_scene(std::int64_t n) {
  static std::map<std::int64_t, CrowdScene> scenes;
  if (const auto it = scenes.find(n); it != scenes.end()) return it->second;
  CrowdScene scene(n);
  const ObstacleSet none;
  OrcaStepScratch scratch;
  ecs::ThreadPool pool(2);
  std::vector<glm::vec2> out(scene.agents.size());
  const float radius = std::sqrt(static_cast<float>(n) / 3.14159265f);
  const int steps = static_cast<int>(radius / (2 * 1.34f * dt));
  for (int i = 0; i < steps; ++i) {
    scene.prefer();
    orca_step(scene.agents, out, none, OrcaSettings{}, dt, scratch, &pool);
    for (std::size_t k = 0; k < out.size(); ++k) {
      scene.agents[k].velocity = out[k];
      scene.agents[k].position += out[k] * dt;
    }
  }
  scene.prefer();
  return scenes.emplace(n, std::move(scene)).first->second;
}

void BM_Orca(benchmark::State& st) {
  const std::int64_t n = st.range(0);
  const auto threads = static_cast<unsigned>(st.range(1));
  const CrowdScene& scene = walked_scene(n);
  const ObstacleSet none;
  const OrcaSettings settings;
  OrcaStepScratch scratch;
  ecs::ThreadPool pool(threads);
  std::vector<glm::vec2> out(scene.agents.size());
  orca_step(scene.agents, out, none, settings, dt, scratch, &pool);  // warms the scratch
  double ns = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    orca_step(scene.agents, out, none, settings, dt, scratch, &pool);
    ns += std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(out.data());
  }
  const double per_agent = ns / (static_cast<double>(st.iterations()) * static_cast<double>(scene.agents.size()));
  st.counters["ns_per_agent"] = per_agent;
  st.counters["core_ns_per_agent"] = per_agent * threads;
  // How hard the scene is: the share of agents the 2-D program cannot satisfy.
  OrcaScratch s;
  std::size_t infeasible = 0;
  for (std::size_t i = 0; i < scene.agents.size(); ++i) {
    orca_lines(i, scene.agents, scratch.grid, none, settings, dt, s);
    glm::vec2 v;
    if (orca_linear_program2(s.lines, scene.agents[i].max_speed, scene.agents[i].preferred, false, v) < s.lines.size())
      ++infeasible;
  }
  st.counters["dense_share"] = static_cast<double>(infeasible) / static_cast<double>(scene.agents.size());
  st.SetItemsProcessed(st.iterations() * n);
}
BENCHMARK(BM_Orca)
    ->Args({1000, 1})
    ->Args({1000, 2})
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
