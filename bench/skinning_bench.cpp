// Skinning benchmarks, in ns per vertex (the argument is the vertex count, so the
// summary line is per vertex):
//   BM_Skinning_Body/<vertices>          the shipped man, linear blend skinning,
//                                        positions and normals (renormalised)
//   BM_Skinning_BodyContinuous/<vertices> the same body with the continuous skin
//   BM_Skinning_4Influences/5000/<n>     a synthetic mesh, four influences per vertex
//                                        over a 67-joint skeleton; n = 1 renormalises
//                                        the normals, 0 does not
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "bench/body_fixture.hpp"
#include "systems/skeleton.hpp"
#include "systems/skinning.hpp"

using namespace simhuman;

namespace {

std::vector<glm::mat4> posed(const BodyModel& m) {
  const auto layout = systems::make_skeleton_layout(m);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  SkeletonPose p{std::vector<glm::vec3>(m.joints.size()), std::vector<glm::mat4>(m.joints.size())};
  for (std::size_t i = 0; i < m.joints.size(); ++i)
    p.angles[i] = layout->min[i] + (layout->max[i] - layout->min[i]) * glm::vec3(u(rng), u(rng), u(rng));
  systems::compute_pose(*layout, p, systems::root_matrix(RootTransform{{1, 0, 2}, 0.3f}));
  return p.world;
}

void run_body(benchmark::State& state, SkinMode mode) {
  const auto& body = bench::shipped_man();
  static const auto lbs = systems::make_skin(*body, SkinMode::linear_blend);
  static const auto cont = systems::make_skin(*body, SkinMode::continuous);
  const SkinAsset& skin = mode == SkinMode::linear_blend ? *lbs : *cont;
  const auto mats = posed(body->model);
  SkinnedMesh out;
  for (auto _ : state) {
    systems::skin_vertices(skin, mats, out);
    benchmark::DoNotOptimize(out.data.data());
    benchmark::ClobberMemory();
  }
  std::size_t blended = 0;
  for (const SkinPartition& p : skin.partitions)
    if (p.influences > 1) blended += p.end - p.begin;
  state.counters["blended_pct"] = 100.0 * static_cast<double>(blended) / skin.vertex_count;
  state.SetLabel(systems::skinning_kernel_name());
}

std::int64_t body_vertices() {
  std::int64_t n = 0;
  for (const Mesh& m : bench::shipped_man()->model.meshes) n += static_cast<std::int64_t>(m.positions.size());
  return n;
}

void BM_Skinning_Body(benchmark::State& state) { run_body(state, SkinMode::linear_blend); }
void BM_Skinning_BodyContinuous(benchmark::State& state) { run_body(state, SkinMode::continuous); }

void BM_Skinning_4Influences(benchmark::State& state) {
  const auto n = static_cast<std::uint32_t>(state.range(0));
  constexpr std::uint32_t joints = 67;
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> pick(0, joints - 1);
  SkinAsset skin;
  skin.vertex_count = n;
  skin.joint_count = joints;
  skin.rest.resize(6 * n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const glm::vec3 p{u(rng), u(rng), u(rng)}, nn = glm::normalize(glm::vec3(u(rng), u(rng), u(rng)) + 1e-3f);
    const float v[6] = {p.x, p.y, p.z, nn.x, nn.y, nn.z};
    for (int c = 0; c < 6; ++c) skin.rest[c * n + i] = v[c];
    for (int k = 0; k < 4; ++k) {
      skin.influence_joints.push_back(static_cast<std::uint16_t>(pick(rng)));
      skin.influence_weights.push_back(0.25f);
    }
  }
  skin.partitions.push_back(SkinPartition{0, n, 4, 0, 0});
  std::vector<glm::mat4> mats(joints);
  BodyModel fake;
  for (std::uint32_t j = 0; j < joints; ++j) {
    JointDef d;
    d.name = std::to_string(j);
    d.parent = j == 0 ? -1 : static_cast<int>(j - 1) / 2;
    d.centre = {u(rng), u(rng), u(rng)};
    d.min = glm::vec3(-1);
    d.max = glm::vec3(1);
    fake.joints.push_back(d);
  }
  mats = posed(fake);
  SkinnedMesh out;
  for (auto _ : state) {
    systems::skin_vertices(skin, mats, out, state.range(1) != 0);
    benchmark::DoNotOptimize(out.data.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(systems::skinning_kernel_name());
}

}  // namespace

BENCHMARK(BM_Skinning_Body)->Arg(body_vertices())->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Skinning_BodyContinuous)->Arg(body_vertices())->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Skinning_4Influences)->Args({5000, 1})->Args({5000, 0})->Unit(benchmark::kMicrosecond);
