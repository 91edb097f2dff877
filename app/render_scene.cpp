// Scenes for the renderer and the viewer (see render_scene.hpp).
#include "app/render_scene.hpp"

#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string_view>

#include "app/crowd_view.hpp"
#include "app/sim/scene_world.hpp"
#include "components/physics.hpp"
#include "io/model_file.hpp"
#include "io/posture_file.hpp"
#include "systems/physics.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"
#if __has_include("io/bodygen.hpp")
#include "io/bodygen.hpp"
#define SIMHUMAN_RENDER_HAS_BODYGEN 1
#endif

#ifndef SIMHUMAN_DATA_DIR
#define SIMHUMAN_DATA_DIR "data"
#endif

namespace simhuman::app {

namespace fs = std::filesystem;

fs::path data_dir() {
  if (const char* d = std::getenv("SIMHUMAN_DATA")) return d;
  return SIMHUMAN_DATA_DIR;
}

namespace {

constexpr std::string_view kReduced = "_reduced";

/// The body's reduced mesh as its level of detail 1: the file beside it with
/// "_reduced" after the stem (data/man.dat -> data/man_reduced.dat), or, for a
/// generated body, the generator's reduced level. The body unchanged when there is none.
std::shared_ptr<const BodyAsset> with_reduced_mesh(std::shared_ptr<const BodyAsset> body, const fs::path& model,
                                                   bool generated) {
  const std::string stem = model.stem().string();
  if (stem.ends_with(kReduced)) return body;
  std::shared_ptr<const BodyAsset> reduced;
  const fs::path file = model.parent_path() / (stem + std::string(kReduced) + model.extension().string());
  try {
    if (!generated && fs::exists(file)) reduced = make_body_asset(io::load_model_with_joints(file));
#ifdef SIMHUMAN_RENDER_HAS_BODYGEN
    if (generated) {
      io::BodyParams p;
      p.sex = stem == "man" ? io::Sex::male : io::Sex::female;
      p.lod = io::BodyLod::reduced;
      reduced = make_body_asset(io::generate_body(p));
    }
#endif
    if (!reduced) return body;
    return with_mesh_lods(*body, {reduced});
  } catch (const std::exception& e) {
    throw std::runtime_error("level of detail '" + file.generic_string() + "' of '" + model.generic_string() +
                             "': " + e.what());
  }
}

// A crowd scene: the run (its people as `simhuman crowd` places them), the plan's
// stage, and the overview camera, or the Trace camera on the scene's camera_follow.
RenderScene build_crowd_scene(const io::Scene& scene) {
  RenderScene rs;
  crowd::CrowdRunOptions ro;
  ro.threads = 0;  // the viewer's frame rate: all cores (a run's outcome does not depend on it)
  auto run = std::make_shared<crowd::CrowdRun>(scene, ro);
  rs.crowd = run;
  rs.world = std::shared_ptr<ecs::World>(run, &run->world());
  rs.source = std::make_shared<const io::Scene>(scene);
  rs.humans = run->people();
  rs.stage = crowd_stage(scene, run->scene().plan);
  update_crowd_stage(rs.stage, run->scene(), run->time());
  systems::update_skeletons(*rs.world);  // the first tick poses them; a still at t = 0 needs it now
  rs.overview = rs.camera = plan_overview(*run->scene().plan, rs.stage, 16.0f / 9.0f);
  rs.mode = render::CameraMode::standard;
  if (scene.crowd.camera_follow && *scene.crowd.camera_follow < static_cast<int>(rs.humans.size()))
    follow_person(rs, *scene.crowd.camera_follow);
  return rs;
}

}  // namespace

void follow_person(RenderScene& rs, int person) {
  rs.follow = person;
  if (rs.mode != render::CameraMode::eye) rs.mode = render::CameraMode::trace;
  if (rs.source) rs.camera = crowd_trace_camera(*rs.source);
}

void advance_crowd(RenderScene& rs, double seconds, double& carry) {
  if (!rs.crowd) return;
  const double dt = rs.crowd->app().scheduler().options().fixed_dt;
  carry += seconds;
  while (carry >= dt - 1e-9) {
    rs.crowd->step();
    carry -= dt;
  }
  update_crowd_stage(rs.stage, rs.crowd->scene(), rs.crowd->time());
}

std::shared_ptr<const BodyAsset> load_render_body(const fs::path& model) {
  static std::map<fs::path, std::shared_ptr<const BodyAsset>> cache;
  std::error_code ec;
  fs::path key = fs::weakly_canonical(model, ec);
  if (ec) key = model;
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  std::shared_ptr<const BodyAsset> body;
  bool generated = false;
  if (fs::exists(model)) {
    body = make_body_asset(io::load_model_with_joints(model));
  } else {
#ifdef SIMHUMAN_RENDER_HAS_BODYGEN
    const std::string stem = model.stem().string();
    if (stem == "man" || stem == "woman") {
      io::BodyParams p;
      p.sex = stem == "man" ? io::Sex::male : io::Sex::female;
      body = make_body_asset(io::generate_body(p));
      generated = true;
    }
#endif
    if (!body) throw std::runtime_error("cannot open model '" + model.generic_string() + "'");
  }
  body = with_reduced_mesh(std::move(body), model, generated);
  cache.emplace(key, body);
  return body;
}

Posture load_render_posture(const fs::path& file, const BodyModel& body) {
  if (fs::exists(file)) return io::read_posture(file, &body);
#ifdef SIMHUMAN_RENDER_HAS_BODYGEN
  for (const Posture& p : io::keyframe_postures())
    if (p.name == file.stem().string()) return p;
#endif
  throw std::runtime_error("cannot open posture " + file.string());
}

RenderScene build_render_scene(const io::Scene& scene, const fs::path& posture) {
  if (scene.has_plan() && !scene.plan.regions.empty()) return build_crowd_scene(scene);
  RenderScene rs;
  SceneWorldOptions options;
  options.posture_override = posture;
  const SceneWorld sw = build_scene_world(*rs.world, scene, SceneLoaders{load_render_body, load_render_posture},
                                          options);
  rs.humans = sw.humans;
  rs.balls = sw.balls;
  rs.stage.half_x = static_cast<float>(scene.room.half_x);
  rs.stage.half_z = static_cast<float>(scene.room.half_z);
  rs.stage.height = static_cast<float>(scene.room.height);
  rs.stage.lights.clear();
  for (const io::SceneLight& l : scene.lights) rs.stage.lights.push_back({l.position, l.color, l.intensity});
  if (rs.stage.lights.empty()) rs.stage.lights.push_back(render::Light{});
  rs.camera.target = scene.camera.target;
  rs.camera.distance = scene.camera.distance;
  rs.camera.yaw = scene.camera.yaw;
  rs.camera.pitch = scene.camera.pitch;
  rs.camera.fov = scene.camera.fov;
  if (auto m = render::parse_camera_mode(scene.camera.mode)) rs.mode = *m;
  return rs;
}

RenderScene load_render_scene(const fs::path& input, const fs::path& posture) {
  std::string ext = input.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".json") return build_render_scene(io::read_scene(input), posture);
  // A model alone: the default room, one light above and one to the side, trace camera.
  io::Scene s;
  io::SceneHuman h;
  h.model = input;
  s.humans.push_back(h);
  s.lights.push_back({glm::vec3(1.5f, 2.8f, 2.0f), glm::vec3(1.0f), 1.0f});
  s.lights.push_back({glm::vec3(-2.5f, 2.5f, -1.0f), glm::vec3(0.6f, 0.65f, 0.8f), 0.6f});
  s.camera.mode = "trace";
  s.camera.distance = 3.2f;
  s.camera.pitch = 0.2f;
  s.camera.yaw = 0.5f;
  return build_render_scene(s, posture);
}

}  // namespace simhuman::app
