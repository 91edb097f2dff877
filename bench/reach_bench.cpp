// Reach IK benchmark: each solver on the shipped man's right arm chain
// (systems::arm_chain), 1,000 random reachable targets — random angles within
// the limits of the chain's joints, the palm placed by forward kinematics, fixed
// seed — each solved from the rest pose with up to 200 iterations. Counters:
// success_rate (palm within 2 cm), iterations (mean sweeps per solve) and
// us_per_solve (CPU time per solve, including resetting the pose). The _Legs
// variants use the knee-bending chain (feet pinned and flat, body balanced) on
// 200 random low targets in front of the body.
//
//   build/bench/simhuman-bench --benchmark_filter=ReachIK
#include <benchmark/benchmark.h>

#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "body_fixture.hpp"
#include "systems/reach.hpp"
#include "systems/skeleton.hpp"

namespace {

using namespace simhuman;

constexpr int kTargets = 1000;
constexpr int kLowTargets = 200;
constexpr int kMaxIterations = 200;
constexpr float kTolerance = 0.02f;

struct ReachCases {
  std::shared_ptr<const SkeletonLayout> layout;
  ReachChain chain;
  SkeletonPose rest;
  std::vector<glm::vec3> targets;
};

ReachCases make_cases(bool with_legs) {
  ReachCases c;
  const BodyModel& model = bench::shipped_man()->model;
  c.layout = systems::make_skeleton_layout(model);
  c.chain = systems::arm_chain(model, Side::right, with_legs);
  const SkeletonLayout& l = *c.layout;
  c.rest.angles.assign(l.size(), glm::vec3(0.0f));
  c.rest.world.resize(l.size());
  systems::compute_pose(l, c.rest, glm::mat4(1.0f));
  std::mt19937 rng(42);
  if (with_legs) {
    // The knee-bending chain keeps the body balanced over flat feet, which random
    // angles do not: its targets are random points low in front instead (0.15-0.5 m
    // above the floor, 0.25-0.45 m ahead of the ankles, on the right-hand side).
    for (int i = 0; i < kLowTargets; ++i) {
      auto u = [&](float a, float b) { return std::uniform_real_distribution<float>(a, b)(rng); };
      c.targets.push_back({u(-0.25f, -0.05f), u(0.15f, 0.5f), u(0.25f, 0.45f)});
    }
    return c;
  }
  for (int i = 0; i < kTargets; ++i) {
    SkeletonPose p = c.rest;
    for (const ChainLink& k : c.chain.links)
      for (int d = 0; d < 3; ++d) {
        float lo = l.min[k.joint][d], hi = l.max[k.joint][d];
        if (k.mirror >= 0)
          lo = std::max(lo, l.min[std::size_t(k.mirror)][d]), hi = std::min(hi, l.max[std::size_t(k.mirror)][d]);
        const float a = std::uniform_real_distribution<float>(lo, hi)(rng);
        p.angles[k.joint][d] = a;
        if (k.mirror >= 0) p.angles[std::size_t(k.mirror)][d] = a;
      }
    systems::compute_pose(l, p, glm::mat4(1.0f));
    c.targets.push_back(systems::effector_position(l, p, c.chain));
  }
  return c;
}

// This thread's CPU time: on a shared machine wall time counts other builds too.
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

const ReachCases& cases(bool with_legs) {
  static const ReachCases arm = make_cases(false);
  static const ReachCases legs = make_cases(true);
  return with_legs ? legs : arm;
}

void BM_ReachIK(benchmark::State& state, ReachSolverKind kind, bool with_legs) {
  const ReachCases& c = cases(with_legs);
  auto solver = systems::make_reach_solver(kind);
  SkeletonPose pose = c.rest;
  double reached = 0, iterations = 0, solves = 0, seconds = 0;
  for (auto _ : state) {
    const double t0 = thread_seconds();
    for (const glm::vec3& target : c.targets) {
      pose.angles = c.rest.angles;  // same sizes: no allocation
      pose.world = c.rest.world;
      const ReachResult r = solver->solve(*c.layout, pose, glm::mat4(1.0f), c.chain, target, kMaxIterations,
                                          kTolerance);
      benchmark::DoNotOptimize(r);
      reached += r.reached;
      iterations += r.iterations;
      solves += 1;
    }
    seconds += thread_seconds() - t0;
  }
  state.counters["success_rate"] = reached / solves;
  state.counters["iterations"] = iterations / solves;
  state.counters["us_per_solve"] = seconds / solves * 1e6;
  state.SetItemsProcessed(static_cast<std::int64_t>(solves));
}

[[maybe_unused]] const bool registered = [] {
  for (ReachSolverKind kind : {ReachSolverKind::adaptive, ReachSolverKind::ccd, ReachSolverKind::fabrik})
    for (bool legs : {false, true})
      benchmark::RegisterBenchmark(
          (std::string(legs ? "BM_ReachIK_Legs/" : "BM_ReachIK/") + systems::reach_solver_name(kind)).c_str(),
          [kind, legs](benchmark::State& s) { BM_ReachIK(s, kind, legs); })
          ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
