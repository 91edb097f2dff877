// Seeing a crowd: what `simhuman render`, `simhuman view` and `simhuman crowd --video`
// share to draw a crowd scene (docs/crowds.md) — the renderer's stage for a floor plan
// (the plan, a sun that reaches every corner of it, the fires and closed doors of the
// moment), the overview camera that frames the plan, the eased Trace camera of a
// video, and the ffmpeg pipe with its progress bar.
//
//   crowd::CrowdRun run(scene);
//   render::HeadlessContext gl;
//   render::Renderer renderer;
//   app::CrowdVideo video(run, scene, renderer, {.file = "evac.mp4"});
//   while (run.moving() && run.time() < 30) { run.step(); video.after_tick(); }
//   video.finish();
#pragma once
#include <cstdio>
#include <memory>
#include <string>

#include "io/scene.hpp"
#include "systems/crowd/run.hpp"
#include "systems/render/camera.hpp"
#include "systems/render/image.hpp"
#include "systems/render/renderer.hpp"

namespace simhuman::app {

/// The stage for a crowd scene: the plan drawn (Stage::plan), lit by a sun from
/// above at an angle (it casts the shadows) and a dimmer fill from the other side,
/// then the scene's own lights, if any.
render::Stage crowd_stage(const io::Scene& scene, std::shared_ptr<const FloorPlan> plan);
/// What changes while the crowd runs: the fires at their present radius and the
/// doors and exits the events have closed.
void update_crowd_stage(render::Stage& stage, const crowd::CrowdScene& cs, double time);
/// The overview of a plan: its drawn floor and its walls' height, seen from above at
/// an angle (render::overview_camera).
render::OrbitCamera plan_overview(const FloorPlan& plan, const render::Stage& stage, float aspect);
/// The Trace camera's distance and pitch on a person in a crowd: high enough to see
/// over the walls near it (2.6 m walls block only what is within about 1 m of the
/// person on the camera's side).
render::OrbitCamera crowd_trace_camera(const io::Scene& scene);

/// A video's camera over a crowd: the Trace camera on one person, easing after it as
/// a film camera would instead of jumping at each step, and the overview when there
/// is nobody to follow or the person has left the building (it glides there).
class CrowdCamera {
 public:
  CrowdCamera(render::OrbitCamera trace, render::OrbitCamera overview, float aspect);
  /// The view `dt` seconds after the last one, following `person` (null or gone:
  /// the overview).
  render::View view(const ecs::World& w, ecs::Entity person, double dt);

 private:
  render::OrbitCamera trace_, overview_, now_;
  float aspect_;
  bool first_ = true;
};

/// Frames piped to ffmpeg as H.264 (`ffmpeg` on PATH, Debian package ffmpeg).
class VideoPipe {
 public:
  VideoPipe(const std::string& file, int width, int height, double fps);
  ~VideoPipe();
  VideoPipe(const VideoPipe&) = delete;
  VideoPipe& operator=(const VideoPipe&) = delete;
  void write(const render::Image& img);
  /// Waits for ffmpeg; throws when it failed.
  void close();

 private:
  FILE* pipe_ = nullptr;
  std::string file_;
};

/// A progress bar on stderr ("\r" on a terminal, every tenth in a log).
void progress_bar(const char* what, int done, int total);

struct CrowdVideoOptions {
  std::string file;
  int width = 640, height = 360;
  double fps = 25;
  /// The person the Trace camera follows (CrowdRun::people order); −1: the scene's
  /// crowd.camera_follow, and with none the overview; −2: the overview.
  int follow = -1;
  /// Simulated seconds to film (from the start); ≤ 0: until the run ends.
  double seconds = 0;
  render::FrameOptions frame;
};

/// When a video's frames fall: every 1/fps simulated seconds from its start, until
/// it has `total` of them (0: no end). Every process of a distributed crowd keeps
/// one, so they agree on when to gather the poses for a frame.
struct FrameClock {
  double next = 0, step = 0.04;
  int frames = 0, total = 0;
  bool done() const { return total > 0 && frames >= total; }
  bool due(double t) const { return !done() && t + 1e-9 >= next; }
  void taken() {
    ++frames;
    next += step;
  }
};
/// The clock of a video with these options starting at `start` s.
FrameClock frame_clock(const CrowdVideoOptions& o, double start);

/// A crowd run filmed while it simulates: after each tick, a frame when one is due
/// (every 1/fps simulated seconds), drawn through `renderer` (a current context) and
/// piped to ffmpeg, with a progress bar.
class CrowdVideo {
 public:
  /// Throws std::runtime_error when `follow` is not one of the run's people (naming
  /// how many there are).
  CrowdVideo(crowd::CrowdRun& run, const io::Scene& scene, render::Renderer& renderer, CrowdVideoOptions options);
  /// Call after each CrowdRun::step().
  void after_tick();
  /// Whether the video has all its frames (the run may go on without it).
  bool done() const { return clock_.done(); }
  /// Closes the video (ffmpeg's exit checked); returns the frames written.
  int finish();
  int frames() const { return clock_.frames; }

 private:
  crowd::CrowdRun& run_;
  render::Renderer& renderer_;
  CrowdVideoOptions o_;
  render::Stage stage_;
  CrowdCamera camera_;
  int follow_ = -1;  ///< the followed person's id (its entity looked up per frame: a replica's come and go)
  std::unique_ptr<VideoPipe> pipe_;
  FrameClock clock_;
};

}  // namespace simhuman::app
