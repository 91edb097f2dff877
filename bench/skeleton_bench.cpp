// Skeleton transform benchmarks: joint angles -> joint world matrices.
//
//   BM_SkeletonTransform/<humans>  the ECS system (gather angles from Joint entities,
//                                  clamp, compute, write JointTransforms) over that
//                                  many shipped men; counter ns_per_joint
//   BM_SkeletonJob/<joints>        the flat job alone over the same skeletons
//                                  (argument = total joints, so the summary line is ns per joint)
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "bench/body_fixture.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

using namespace simhuman;

namespace {

using bench::shipped_man;

void randomise(ecs::World& w, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  w.each<Joint>([&](Joint& j) { j.angles = j.min + (j.max - j.min) * glm::vec3(u(rng), u(rng), u(rng)); });
}

void BM_SkeletonTransform(benchmark::State& state) {
  const int humans = static_cast<int>(state.range(0));
  ecs::World w;
  for (int i = 0; i < humans; ++i)
    systems::spawn_person(w, shipped_man(), RootTransform{{float(i % 100), 0, float(i / 100)}, 0.01f * i});
  systems::attach_skeletons(w);
  std::mt19937 rng(1);
  randomise(w, rng);
  const double joints = static_cast<double>(humans) * shipped_man()->model.joints.size();
  for (auto _ : state) {
    systems::update_skeletons(w);
    benchmark::ClobberMemory();
  }
  state.counters["joints"] = joints;
  state.counters["ns_per_joint"] = benchmark::Counter(joints, benchmark::Counter::kIsIterationInvariantRate |
                                                                  benchmark::Counter::kInvert);
}
BENCHMARK(BM_SkeletonTransform)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_SkeletonJob(benchmark::State& state) {
  const auto layout = systems::make_skeleton_layout(shipped_man()->model);
  const std::size_t n = layout->size();
  const std::size_t humans = static_cast<std::size_t>(state.range(0)) / n;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<SkeletonPose> ss(humans, SkeletonPose{std::vector<glm::vec3>(n), std::vector<glm::mat4>(n)});
  for (SkeletonPose& s : ss)
    for (std::size_t i = 0; i < n; ++i)
      s.angles[i] = layout->min[i] + (layout->max[i] - layout->min[i]) * glm::vec3(u(rng), u(rng), u(rng));
  const glm::mat4 root = systems::root_matrix(RootTransform{{1, 0, 2}, 0.3f});
  for (auto _ : state) {
    for (SkeletonPose& s : ss) {
      systems::SkeletonJob job;
      job.parents = layout->parents;
      job.centres = layout->centres;
      job.angles = s.angles;
      job.root = root;
      job.world = s.world;
      job.run();
    }
    benchmark::ClobberMemory();
  }
}
// 1000 and 10000 men of 19 joints.
BENCHMARK(BM_SkeletonJob)->Arg(19000)->Arg(190000)->Unit(benchmark::kMicrosecond);

}  // namespace
