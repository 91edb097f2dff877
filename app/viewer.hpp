// The interactive viewer's state and actions (`simhuman view`), kept free of GLFW
// and ImGui so every key and menu action is a plain function the tests call.
//
// Keys (as in the dissertation's program): Q/W rotate the active body part about
// x (− / +), A/S about y, Z/X about z, always within the joint's limits. The left
// mouse button drags the camera round its focus, the right button (drag up/down)
// and the wheel zoom.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "app/render_scene.hpp"

namespace simhuman::app {

struct Viewer {
  RenderScene scene;
  int active_human = 0;   ///< index into scene.humans
  int active_joint = 0;   ///< index into that human's joints
  bool animating = false;
  double time = 0;        ///< seconds of animation so far
  float key_step = 0.05f; ///< radians per key press
  render::FrameOptions options;
  std::string message;    ///< last action's result, shown in the status line
};

/// A viewer over a scene file or a model (see load_render_scene).
Viewer make_viewer(const std::filesystem::path& input);
/// File | Open: a .dat/.wrl model or a .json scene replaces what is shown.
void open_file(Viewer& v, const std::filesystem::path& path);

/// Rotates the active part about axis (0 x, 1 y, 2 z) by sign * key_step, clamped
/// to its limits. Returns false when nothing moved (at a limit, fixed, no human).
bool rotate_active(Viewer& v, int axis, float sign);
/// Q W A S Z X (either case) as above, and the ball keys: ' throws the first ball
/// straight up (4 m/s, starting the animation), / drops it from 1.5 m where it is.
/// Returns true if the key is one of them.
bool handle_key(Viewer& v, char key);
/// The ball keys as functions; false when the scene has no ball.
bool throw_ball_up(Viewer& v);
bool drop_ball(Viewer& v);
/// Mouse: button 0 rotates the camera by the drag (pixels), button 1 zooms.
void drag(Viewer& v, float dx, float dy, int button);
/// Mouse wheel: zoom in for positive steps.
void scroll(Viewer& v, float steps);

/// Edit | Change Active: the active human's body part names, and choosing one.
std::vector<std::string> part_names(const Viewer& v);
void set_active_part(Viewer& v, int joint);
void set_active_human(Viewer& v, int human);
std::string active_part_name(const Viewer& v);

/// Edit | Export / Import Posture: every joint of the active human, .pos format.
void export_posture(const Viewer& v, const std::filesystem::path& path);
void import_posture(Viewer& v, const std::filesystem::path& path);

/// Edit | Start/Stop Animation.
void toggle_animation(Viewer& v);
/// Advances the animation by dt (humans swing arms and legs as if walking on the
/// spot, balls fall and bounce) and updates the skeletons.
void tick(Viewer& v, double dt);

/// View | Standard / Trace / Eye / Debug.
void set_camera_mode(Viewer& v, render::CameraMode m);
render::View current_view(const Viewer& v, float aspect);

/// The on-screen line: fps, camera mode, active human and part.
std::string status_line(const Viewer& v, double fps);
/// Help | About.
std::string about_text();

}  // namespace simhuman::app
