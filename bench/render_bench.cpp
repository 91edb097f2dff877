// Rendering a crowd headless (EGL: Mesa's llvmpipe on a machine without a GPU, the
// GPU's driver elsewhere):
//   BM_RenderCrowd/<humans>   wall-clock time of one 1280x720 frame (4x multisampled,
//                             shadows, read back) of a grid of shipped men and women,
//                             1.2 m apart, seen from 6 m up at the crowd's front edge
// Counters: humans drawn, at the full and the reduced mesh, culled; draw calls (lit and
// shadow: `draws` as made, in llvmpipe's runs, `gpu_draws` as a GPU makes them, one
// per body mesh and pass); triangles, vertices and bytes uploaded per frame; gather_ms and
// gather_cpu_ms, the CPU's share of a frame (culling, levels, staging) in wall-clock
// and thread CPU time; and memory per human: the renderer's staging,
// and the process's resident-set peak while rendering over what the world took
// (llvmpipe's buffers and binning included). Run one size per process for the
// memory figures: the first benchmark of a process also pays the driver's
// one-time costs, and later ones reuse memory earlier ones freed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "app/sim/scene_world.hpp"
#include "components/body_asset.hpp"
#include "io/model_file.hpp"
#include "io/posture_file.hpp"
#include "systems/render/context.hpp"
#include "systems/render/renderer.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

using namespace simhuman;

namespace {

const std::filesystem::path kData = SIMHUMAN_BENCH_DATA_DIR;

// A shipped body with its reduced mesh as level of detail 1.
std::shared_ptr<const BodyAsset> shipped(const std::string& name) {
  const auto full = make_body_asset(io::load_model_with_joints(kData / (name + ".dat")));
  return with_mesh_lods(*full, {make_body_asset(io::load_model_with_joints(kData / (name + "_reduced.dat")))});
}

// Kilobytes from /proc/self/status ("VmRSS", "VmHWM"); 0 where there is none.
long status_kb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string k;
  long v = 0;
  while (f >> k) {
    if (k == std::string(key) + ":") {
      f >> v;
      return v;
    }
    std::getline(f, k);
  }
  return 0;
}

// Resets the peak resident set (VmHWM) to the current one (Linux 4.0 and later).
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }

void BM_RenderCrowd(benchmark::State& state) {
  const int humans = static_cast<int>(state.range(0));
  static const render::HeadlessContext gl;  // one per process, as `simhuman render` has
  static const std::shared_ptr<const BodyAsset> bodies[2] = {shipped("man"), shipped("woman")};
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(humans))));
  const float spacing = 1.2f, half = 0.5f * spacing * static_cast<float>(side);
  auto world = std::make_unique<ecs::World>();
  const Posture walk = io::read_posture(kData / "walk1.pos", &bodies[0]->model);
  for (int i = 0; i < humans; ++i) {
    const glm::vec3 at(spacing * (static_cast<float>(i % side) + 0.5f) - half, 0,
                       spacing * (static_cast<float>(i / side) + 0.5f) - half);
    const ecs::Entity p = systems::spawn_person(*world, bodies[i % 2], RootTransform{at, 0.7f * static_cast<float>(i)});
    if (i % 3) app::apply_posture(*world, p, walk);
  }
  systems::attach_skeletons(*world);
  systems::update_skeletons(*world);
  render::Stage stage;
  stage.half_x = stage.half_z = half + 2;
  stage.lights = {render::Light{{0.0f, 6.0f, half}, glm::vec3(1.0f), 1.2f},
                  render::Light{{-half, 6.0f, 0.0f}, glm::vec3(0.7f), 1.0f},
                  render::Light{{half, 6.0f, -half}, glm::vec3(0.7f), 1.0f}};
  render::View view;
  view.eye = {0.0f, 6.0f, half + 1.0f};
  view.view = glm::lookAt(view.eye, glm::vec3(0.0f), glm::vec3(0, 1, 0));
  view.projection = glm::perspective(0.8f, 1280.0f / 720.0f, 0.05f, 400.0f);
  const long rss_world = status_kb("VmRSS");
  reset_peak_rss();
  render::FrameStats stats;
  {
    render::Renderer renderer;
    benchmark::DoNotOptimize(renderer.render(*world, stage, view, {}, 1280, 720));  // shaders, bodies uploaded
    for (auto _ : state) {
      const render::Image img = renderer.render(*world, stage, view, {}, 1280, 720);
      benchmark::DoNotOptimize(img.rgba.data());
    }
    stats = renderer.stats();
  }
  const double n = humans;
  state.counters["drawn"] = static_cast<double>(stats.drawn);
  state.counters["drawn_full"] = static_cast<double>(stats.drawn_per_lod[0]);
  state.counters["drawn_reduced"] = static_cast<double>(stats.drawn - stats.drawn_per_lod[0]);
  state.counters["culled"] = static_cast<double>(stats.culled);
  state.counters["draws"] = static_cast<double>(stats.draws + stats.shadow_draws);        // llvmpipe's runs
  state.counters["gpu_draws"] = static_cast<double>(stats.meshes + stats.shadow_meshes);  // without them
  state.counters["triangles"] = static_cast<double>(stats.triangles);
  state.counters["upload_bytes"] = static_cast<double>(stats.upload_bytes);
  state.counters["vertices"] = static_cast<double>(stats.vertices);
  state.counters["gather_ms"] = stats.gather_ms;
  state.counters["gather_cpu_ms"] = stats.gather_cpu_ms;
  state.counters["staging_B_per_human"] = static_cast<double>(stats.staging_bytes) / n;
  // Most of the resident-set growth is the driver's, whatever the crowd (shaders,
  // the multisampled framebuffer, binned scenes): the total says how much.
  const double grown = 1024.0 * static_cast<double>(status_kb("VmHWM") - rss_world);
  state.counters["render_peak_rss_MB"] = grown / (1024.0 * 1024.0);
  state.counters["peak_rss_B_per_human"] = grown / n;
}

}  // namespace

// A frame takes seconds on llvmpipe: two timed frames after a warm-up one.
BENCHMARK(BM_RenderCrowd)->Arg(1000)->Arg(10000)->Iterations(2)->UseRealTime()->Unit(benchmark::kMillisecond);
