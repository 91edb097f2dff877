// Seeing a crowd (see crowd_view.hpp).
#include "app/crowd_view.hpp"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <glm/geometric.hpp>

namespace simhuman::app {

render::Stage crowd_stage(const io::Scene& scene, std::shared_ptr<const FloorPlan> plan) {
  render::Stage s;
  s.plan = std::move(plan);
  s.half_x = static_cast<float>(scene.room.half_x);
  s.half_z = static_cast<float>(scene.room.half_z);
  s.height = static_cast<float>(scene.room.height);
  // A point light falls off with the square of the distance, so over a plan tens of
  // metres across the far rooms went dark: a sun lights every part alike. From the
  // south-east and high (about 60°), so shadows are short and do not hide people.
  render::Light sun;
  sun.directional = true;
  sun.position = glm::normalize(glm::vec3(0.35f, 1.0f, 0.45f));
  sun.color = glm::vec3(1.0f, 0.97f, 0.9f);
  sun.intensity = 0.85f;
  render::Light fill;
  fill.directional = true;
  fill.position = glm::normalize(glm::vec3(-0.5f, 0.6f, -0.4f));
  fill.color = glm::vec3(0.7f, 0.75f, 0.85f);
  fill.intensity = 0.3f;
  s.lights = {sun, fill};
  for (const io::SceneLight& l : scene.lights)
    if (s.lights.size() < 8) s.lights.push_back({l.position, l.color, l.intensity, false});
  s.ambient = 0.3f;
  s.sky = glm::vec3(0.12f, 0.13f, 0.16f);
  return s;
}

void update_crowd_stage(render::Stage& stage, const crowd::CrowdScene& cs, double time) {
  stage.fires.clear();
  for (const crowd::Fire& f : cs.fires)
    if (const float r = f.radius_at(time); r > 0) stage.fires.push_back({f.centre, r});
  stage.closed.clear();
  const FloorPlan& plan = *cs.plan;
  for (std::size_t i = 0; i < plan.doors.size() && i < cs.door_open.size(); ++i)
    if (!cs.door_open[i]) stage.closed.push_back({plan.doors[i].a, plan.doors[i].b, false});
  for (std::size_t i = 0; i < plan.exits.size() && i < cs.exit_open.size(); ++i)
    if (!cs.exit_open[i]) stage.closed.push_back({plan.exits[i].a, plan.exits[i].b, true});
}

render::OrbitCamera plan_overview(const FloorPlan& plan, const render::Stage& stage, float aspect) {
  const PlanBounds b = render::plan_floor_bounds(plan);
  return render::overview_camera({b.lo.x, 0.0f, b.lo.y}, {b.hi.x, stage.plan_wall_height, b.hi.y}, aspect);
}

render::OrbitCamera crowd_trace_camera(const io::Scene& scene) {
  render::OrbitCamera c;
  c.yaw = scene.camera.yaw;
  c.fov = scene.camera.fov;
  c.pitch = 0.9f;
  c.distance = 9.0f;
  return c;
}

CrowdCamera::CrowdCamera(render::OrbitCamera trace, render::OrbitCamera overview, float aspect)
    : trace_(trace), overview_(overview), now_(overview), aspect_(aspect) {}

render::View CrowdCamera::view(const ecs::World& w, ecs::Entity person, double dt) {
  render::OrbitCamera want = overview_;
  if (person != ecs::null_entity && w.alive(person))
    if (const auto c = render::human_centre(w, person)) {
      want = trace_;
      want.target = *c;
    }
  // Eases with a time constant of 0.4 s: steady on a walking person's sway, and a
  // glide (not a cut) to the overview when the person has gone out.
  const auto k = first_ ? 1.0f : static_cast<float>(1.0 - std::exp(-dt / 0.4));
  first_ = false;
  now_.target += (want.target - now_.target) * k;
  now_.distance += (want.distance - now_.distance) * k;
  now_.pitch += (want.pitch - now_.pitch) * k;
  now_.yaw += (want.yaw - now_.yaw) * k;
  now_.fov += (want.fov - now_.fov) * k;
  return render::orbit_view(now_, now_.target, aspect_);
}

VideoPipe::VideoPipe(const std::string& file, int width, int height, double fps) : file_(file) {
  if (file.find('\'') != std::string::npos) throw std::runtime_error("video file name with a quote: " + file);
  const std::string cmd = "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgba -s " + std::to_string(width) + "x" +
                          std::to_string(height) + " -r " + std::to_string(fps) +
                          " -i - -an -c:v libx264 -preset veryfast -pix_fmt yuv420p -movflags +faststart '" + file +
                          "'";
  pipe_ = popen(cmd.c_str(), "w");
  if (!pipe_) throw std::runtime_error("cannot start ffmpeg (Debian package ffmpeg)");
}

VideoPipe::~VideoPipe() {
  if (pipe_) pclose(pipe_);
}

void VideoPipe::write(const render::Image& img) {
  if (std::fwrite(img.rgba.data(), 1, img.rgba.size(), pipe_) != img.rgba.size())
    throw std::runtime_error("ffmpeg stopped accepting frames for " + file_);
}

void VideoPipe::close() {
  FILE* p = std::exchange(pipe_, nullptr);
  if (p && pclose(p) != 0) throw std::runtime_error("ffmpeg failed writing " + file_);
}

void progress_bar(const char* what, int done, int total) {
  const bool tty = isatty(2) != 0;
  if (!tty && done != total && done % std::max(1, total / 10) != 0) return;
  const int width = 30, filled = total ? done * width / total : width;
  std::fprintf(stderr, "%s%s [%.*s%*s] %3d%% frame %d/%d%s", tty ? "\r" : "", what, filled,
               "##############################", width - filled, "", total ? 100 * done / total : 100, done, total,
               tty ? "" : "\n");
  if (tty && done == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

namespace {

int checked_follow(const crowd::CrowdRun& run, const io::Scene& scene, int follow) {
  const auto people = static_cast<int>(run.people().size());
  if (follow < -1) return -1;  // told to follow nobody: the overview
  if (follow >= people)
    throw std::runtime_error("--follow " + std::to_string(follow) + ": the crowd has " + std::to_string(people) +
                             " people (0.." + std::to_string(people - 1) + ")");
  if (follow >= 0) return follow;
  const int scene_follow = scene.crowd.camera_follow.value_or(-1);
  return scene_follow < people ? scene_follow : -1;
}

float aspect_of(const CrowdVideoOptions& o) { return static_cast<float>(o.width) / static_cast<float>(o.height); }

}  // namespace

CrowdVideo::CrowdVideo(crowd::CrowdRun& run, const io::Scene& scene, render::Renderer& renderer,
                       CrowdVideoOptions options)
    : run_(run),
      renderer_(renderer),
      o_(std::move(options)),
      stage_(crowd_stage(scene, run.scene().plan)),
      camera_(crowd_trace_camera(scene), plan_overview(*run.scene().plan, stage_, aspect_of(o_)), aspect_of(o_)) {
  follow_ = checked_follow(run, scene, o_.follow);  // before ffmpeg makes an empty file
  pipe_ = std::make_unique<VideoPipe>(o_.file, o_.width, o_.height, o_.fps);
  clock_ = frame_clock(o_, run.time());
}

FrameClock frame_clock(const CrowdVideoOptions& o, double start) {
  FrameClock c;
  c.next = start;
  c.step = 1.0 / o.fps;
  // The length known ahead only when it is given; else the bar counts up to the
  // scene's longest plausible run and ends early with it.
  c.total = o.seconds > 0 ? std::max(1, static_cast<int>(std::lround(o.seconds * o.fps))) : 0;
  return c;
}

void CrowdVideo::after_tick() {
  if (!clock_.due(run_.time())) return;
  update_crowd_stage(stage_, run_.scene(), run_.time());
  const ecs::Entity person = follow_ >= 0 ? run_.people()[static_cast<std::size_t>(follow_)] : ecs::null_entity;
  const render::View v = camera_.view(run_.world(), person, clock_.frames ? clock_.step : 0.0);
  pipe_->write(renderer_.render(run_.world(), stage_, v, o_.frame, o_.width, o_.height));
  clock_.taken();
  if (clock_.total > 0) progress_bar("video", clock_.frames, clock_.total);
}

int CrowdVideo::finish() {
  pipe_->close();
  return clock_.frames;
}

}  // namespace simhuman::app
