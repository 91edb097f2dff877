// The interactive viewer's state and actions (`simhuman view`), kept free of GLFW
// and ImGui so every key and menu action is a plain function the tests call.
//
// Keys (as in the dissertation's program, Appendix "Summary of keys" and
// Implementation §3.2, OnKeyDown / OnKeyUp):
//   Q/W, A/S, Z/X   rotate the active body part about x, y, z (− / +), within its limits
//   Up / Down       the active human walks forwards / backwards while the key is held
//   Left / Right    it turns 45° left / right (on the planted foot)
//   Shift+Left/Right  it side-steps left / right while the keys are held
//   Space           it grasps the first ball with the nearer hand (if within reach),
//                   or drops the ball it holds
//   C               it kicks the ball (right foot)
//   B               it follows the ball, catches it and throws it back to the other human
//   ' and /         the first ball is thrown straight up / dropped from 1.5 m
// The left mouse button drags the camera round its focus, the right button (drag
// up/down) and the wheel zoom. Edit | Demo starts the two-human ball game.
//
// A crowd scene (docs/crowds.md) is its crowd::CrowdRun: it animates from the start,
// tick() steps the crowd, and its people are not actors (the crowd moves them).
//
// Behaviour: the viewer drives the scene's world with a simhuman::Simulation
// (app/sim/simulation.hpp), so walking, reaching, the agents, the skeleton and the
// physics all run in the Simulation's fixed-step schedule; tick() only advances it.
//
// Keys and agents: an agent (systems/agent.hpp) sets its human's walk command every
// step, so the keys and an agent cannot both drive one human. The walking keys and
// Space take the active human over: its agent is parked (kept in the Viewer, out of
// the world) and the others play on without it; B (and Edit | Demo) puts the parked
// agent back. C on a human that is not playing makes it an agent for that one kick
// only (Simulation::kick needs one); when the kick is over the keys have it again.
// Humans that cannot be made actors (a body without the dissertation's joints or
// postures, or one whose legs cannot make its stature's stride within their limits,
// like the tests' tube body) stand; their parts still rotate, and the walking keys
// say why they cannot act.
#pragma once
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/render_scene.hpp"
#include "app/sim/simulation.hpp"

namespace simhuman::app {

struct Viewer {
  RenderScene scene;
  /// Drives scene.world; declared after `scene` so it goes first (it refers to the world).
  std::unique_ptr<Simulation> sim;
  /// Per scene human: empty if it is an actor (can walk and act), else why it is not.
  std::vector<std::string> not_actor;
  /// Per scene human: its agent while the keys drive it (see above).
  std::vector<std::optional<Agent>> parked;
  /// Per scene human: its agent was made by C for one kick, and goes when the kick ends.
  std::vector<bool> kick_only;
  int active_human = 0;  ///< index into scene.humans
  int active_joint = 0;  ///< index into that human's joints
  bool animating = false;
  double time = 0;             ///< seconds of animation so far (wall time fed to tick)
  float key_step = 0.05f;      ///< radians per key press
  bool playing_catch = false;  ///< play_catch was called on the first two humans with the first ball
  bool demo = false;           ///< Edit | Demo: the Trace camera follows whoever is after the ball
  int followed_human = -1;     ///< in the demo, the human the camera follows (index into scene.humans)
  render::FrameOptions options;
  double crowd_carry = 0;  ///< a crowd scene's part of a tick not yet stepped (tick)
  std::string message;     ///< last action's result, shown in the status line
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

/// The keys that make the active human act (OnKeyDown / OnKeyUp in the dissertation).
enum class ViewerKey { up, down, left, right, space, c, b };
/// A key pressed (`shift`: a Shift key is held). Up / Down start walking forwards /
/// backwards; Left / Right turn 45° (+π/4 / −π/4), with Shift they start side
/// steps; Space grasps the first ball with the nearer hand when the palm is within
/// reach, or drops the ball if the human holds it (zero velocity); C kicks; B plays
/// catch with the first two humans (if not yet; else it brings back the human's
/// parked agent) and sends the active human after the ball. Each starts the animation. Returns whether the human acted (false, with
/// the reason in v.message, when it is not an actor, there is no ball, the ball is
/// out of reach, ...).
bool key_down(Viewer& v, ViewerKey key, bool shift);
/// A key released: Up / Down / (Shift+)Left / Right stop the walk they started (the
/// human stops at its next footfall). Releasing Shift before the arrow still stops a
/// side step. Other keys do nothing on release.
void key_up(Viewer& v, ViewerKey key, bool shift);
/// Whether scene human `human` can walk and act (its body has the dissertation's joints).
bool is_actor(const Viewer& v, int human);
/// Edit | Demo: the first two humans play catch with the first ball, the animation
/// runs and the Trace camera follows whoever is after the ball (its chaser, else its
/// receiver, else its holder). Throws std::runtime_error naming what is missing when
/// the scene has fewer than two actors or no ball.
void start_demo(Viewer& v);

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
/// When animating, advances the simulation by dt seconds of frame time (the
/// schedule's fixed-step accumulator turns it into whole 1/60 s steps of walking,
/// actions, agents, skeleton and physics); in the demo, updates which human the
/// camera follows.
void tick(Viewer& v, double dt);

/// View | Standard / Trace / Eye / Debug.
void set_camera_mode(Viewer& v, render::CameraMode m);
/// The camera for the current mode; Trace and Eye follow the active human, or in the
/// demo the human after the ball.
render::View current_view(const Viewer& v, float aspect);

/// The on-screen line: fps, camera mode, active human and part, its walk state.
std::string status_line(const Viewer& v, double fps);
/// Help | About: the program and every key.
std::string about_text();

/// `simhuman demo` with a display: opens the viewer window on `scene` (empty: the
/// shipped data/scenes/room.json) and starts the demo. Returns 0 when the window is
/// closed. Defined in cmd_view.cpp (it needs the window); throws when there is no display.
int run_viewer_demo(const std::string& scene);

}  // namespace simhuman::app
