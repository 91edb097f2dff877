// The viewer's actions (see viewer.hpp).
#include "app/viewer.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "app/sim/scene_world.hpp"
#include "components/agent.hpp"
#include "components/joint.hpp"
#include "components/keyframe.hpp"
#include "components/reach.hpp"
#include "components/walk.hpp"
#include "io/posture_file.hpp"
#include "systems/actions.hpp"
#include "systems/agent.hpp"
#include "systems/physics.hpp"
#include "systems/reach.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"
#include "systems/walk.hpp"

namespace simhuman::app {

namespace {

constexpr float kTurn = 0.78539816f;  // the dissertation's 45° per arrow press, radians

Joint* active_joint(Viewer& v) {
  if (v.active_human < 0 || v.active_human >= static_cast<int>(v.scene.humans.size())) return nullptr;
  if (!v.scene.world->alive(v.scene.humans[v.active_human])) return nullptr;  // a crowd's person who has left
  const Person& p = v.scene.world->get<Person>(v.scene.humans[v.active_human]);
  if (v.active_joint < 0 || v.active_joint >= static_cast<int>(p.joints.size())) return nullptr;
  return &v.scene.world->get<Joint>(p.joints[v.active_joint]);
}

/// A Simulation over a scene's world, with every human that can be one made an actor.
struct Driven {
  std::unique_ptr<Simulation> sim;
  std::vector<std::string> not_actor;
};

Driven drive(RenderScene& scene) {
  Driven d;
  if (scene.crowd) {
    // The crowd's run moves its people (tick steps it): none is an actor.
    d.not_actor.assign(scene.humans.size(), "a crowd's person: the crowd moves it");
    return d;
  }
  SimulationOptions o;
  o.data_dir = data_dir();
  o.threads = 1;  // the viewer's scenes are two humans: a pool would cost more than it saves
  d.sim = std::make_unique<Simulation>(*scene.world, o);
  for (ecs::Entity h : scene.humans) {
    try {
      d.sim->make_actor(h, o.data_dir);
      d.not_actor.emplace_back();
    } catch (const std::exception& e) {
      // A body without the dissertation's joints or postures, or whose legs cannot
      // make its stride, cannot walk or act; it still stands and its parts still rotate.
      d.not_actor.emplace_back(e.what());
    }
  }
  // The Simulation registers its plugins' systems when it is made; building the
  // schedule now reports a bad one here rather than at the first frame, and
  // tick() drives the scheduler's accumulator directly.
  d.sim->scheduler().build();
  return d;
}

void adopt(Viewer& v, RenderScene scene) {
  Driven d = drive(scene);
  v.sim.reset();  // before the world it drives goes
  v.scene = std::move(scene);
  v.sim = std::move(d.sim);
  v.not_actor = std::move(d.not_actor);
  v.parked.assign(v.scene.humans.size(), std::nullopt);
  v.kick_only.assign(v.scene.humans.size(), false);
  v.active_human = 0;
  v.active_joint = 0;
  v.animating = false;
  v.time = 0;
  v.playing_catch = false;
  v.demo = false;
  v.followed_human = -1;
  v.crowd_carry = 0;
  if (v.scene.crowd) {
    v.animating = true;  // a crowd scene is there to watch the crowd move
    if (v.scene.follow >= 0) v.active_human = v.scene.follow;
  }
}

std::string human_name(int i) { return "human " + std::to_string(i + 1); }

/// The active human if it is an actor; otherwise null, with the reason in v.message.
ecs::Entity active_actor(Viewer& v) {
  if (v.active_human < 0 || v.active_human >= static_cast<int>(v.scene.humans.size())) {
    v.message = "no human to move";
    return ecs::null_entity;
  }
  if (!is_actor(v, v.active_human)) {
    v.message = human_name(v.active_human) + " cannot walk or act (it just stands): " + v.not_actor[v.active_human];
    return ecs::null_entity;
  }
  return v.scene.humans[v.active_human];
}

int human_index(const Viewer& v, ecs::Entity e) {
  for (std::size_t i = 0; i < v.scene.humans.size(); ++i)
    if (v.scene.humans[i] == e) return static_cast<int>(i);
  return -1;
}

/// The person whose joint holds the ball, or null.
ecs::Entity ball_holder(const Viewer& v, ecs::Entity ball) {
  const ecs::World& w = *v.scene.world;
  const Grasped* g = w.try_get<Grasped>(ball);
  if (!g) return ecs::null_entity;
  for (ecs::Entity h : v.scene.humans)
    for (ecs::Entity j : w.get<Person>(h).joints)
      if (j == g->joint) return h;
  return ecs::null_entity;
}

/// Takes a human's agent out of the world, undoing what it was doing to the body
/// (a reach, a clip, arms left to other systems) and to the ball's game.
Agent remove_agent(Viewer& v, int i) {
  Agent a = v.scene.world->get<Agent>(v.scene.humans[i]);
  systems::detach_agent(*v.scene.world, v.scene.humans[i]);
  v.kick_only[i] = false;
  return a;
}

/// The keys take human i over from its agent (if it has one). Returns a note for the message.
std::string take_over(Viewer& v, int i) {
  if (!v.scene.world->has<Agent>(v.scene.humans[i])) return "";
  const bool kick = v.kick_only[i];
  Agent a = remove_agent(v, i);
  if (kick) return " (the kick is cut short)";
  v.parked[i] = std::move(a);
  return " (the keys take over from its agent; B gives it back)";
}

/// Puts human i's parked agent back, home and partner as they were. Returns whether it had one.
bool rejoin(Viewer& v, int i) {
  ecs::World& w = *v.scene.world;
  const ecs::Entity h = v.scene.humans[i];
  if (!v.parked[i] || w.has<Agent>(h)) return false;
  const Agent a = std::move(*v.parked[i]);
  v.parked[i].reset();
  if (!w.alive(a.ball) || (!a.partner.is_null() && !w.alive(a.partner))) return false;
  systems::attach_agent(w, h, a.ball, a.partner, a.actions);
  w.get<Agent>(h).home = a.home;
  return true;
}

/// The first two humans play catch with the first ball: started once, and any of
/// the two the keys took over rejoins.
void ensure_catch(Viewer& v) {
  if (v.playing_catch) {
    for (int i = 0; i < 2; ++i) rejoin(v, i);
    return;
  }
  if (v.scene.humans.size() < 2 || !is_actor(v, 0) || !is_actor(v, 1))
    throw std::runtime_error("playing catch needs two humans that can act (the first two of the scene)");
  if (v.scene.balls.empty()) throw std::runtime_error("playing catch needs a ball in the scene");
  v.sim->play_catch(v.scene.humans[0], v.scene.humans[1], v.scene.balls[0]);
  for (int i = 0; i < 2; ++i) {
    v.kick_only[i] = false;
    v.parked[i].reset();
  }
  v.playing_catch = true;
}

bool grasp_or_drop(Viewer& v, ecs::Entity h) {
  const ecs::Entity ball = v.scene.balls[0];
  ecs::World& w = *v.scene.world;
  const ecs::Entity holder = ball_holder(v, ball);
  if (holder == h) {
    // Let go where the hand is; the ball passes through the body it leaves.
    systems::release_ball(w, ball, glm::dvec3(0.0), h);
    if (BallPlay* play = w.try_get<BallPlay>(ball)) play->holder = ecs::null_entity;  // free: an agent may go after it
    v.message = "dropped the ball";
    return true;
  }
  if (!holder.is_null()) {
    v.message = "the ball is held by " + human_name(human_index(v, holder));
    return false;
  }
  const glm::vec3 at(w.get<BallState>(ball).position);
  const float dl = glm::length(v.sim->hand_position(h, Side::left) - at);
  const float dr = glm::length(v.sim->hand_position(h, Side::right) - at);
  const Side side = dl < dr ? Side::left : Side::right;
  if (!v.sim->grasp(h, ball, side)) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "the ball is out of reach (%.2f m from the nearer hand)", std::min(dl, dr));
    v.message = buf;
    return false;
  }
  v.message = side == Side::left ? "grasped the ball with the left hand" : "grasped the ball with the right hand";
  return true;
}

void follow_ball(Viewer& v) {
  v.followed_human = -1;
  if (v.scene.balls.empty()) return;
  const BallPlay* play = v.scene.world->try_get<BallPlay>(v.scene.balls[0]);
  if (!play) return;
  for (ecs::Entity e : {play->chaser, play->receiver, play->holder}) {
    const int i = e.is_null() ? -1 : human_index(v, e);
    if (i >= 0) {
      v.followed_human = i;
      return;
    }
  }
}

}  // namespace

Viewer make_viewer(const std::filesystem::path& input) {
  Viewer v;
  adopt(v, load_render_scene(input));
  v.message = "loaded " + input.filename().string();
  return v;
}

void open_file(Viewer& v, const std::filesystem::path& path) {
  RenderScene s = load_render_scene(path);  // throws before anything changes
  adopt(v, std::move(s));
  v.message = "opened " + path.filename().string();
}

bool is_actor(const Viewer& v, int human) {
  return human >= 0 && human < static_cast<int>(v.not_actor.size()) && v.not_actor[human].empty();
}

bool rotate_active(Viewer& v, int axis, float sign) {
  Joint* j = active_joint(v);
  if (!j || axis < 0 || axis > 2) return false;
  const glm::vec3 before = j->angles;
  glm::vec3 a = j->angles;
  a[axis] += sign * v.key_step;
  j->set_angles(a);
  const bool moved = j->angles != before;
  if (moved) systems::update_skeletons(*v.scene.world);
  v.message = moved ? std::string(j->name) + " " + "xyz"[axis] + " = " + std::to_string(j->angles[axis])
                    : std::string(j->name) + (j->fixed ? " is fixed" : " is at its limit");
  return moved;
}

bool handle_key(Viewer& v, char key) {
  switch (key) {
    case 'q':
    case 'Q':
      rotate_active(v, 0, -1);
      return true;
    case 'w':
    case 'W':
      rotate_active(v, 0, +1);
      return true;
    case 'a':
    case 'A':
      rotate_active(v, 1, -1);
      return true;
    case 's':
    case 'S':
      rotate_active(v, 1, +1);
      return true;
    case 'z':
    case 'Z':
      rotate_active(v, 2, -1);
      return true;
    case 'x':
    case 'X':
      rotate_active(v, 2, +1);
      return true;
    case '\'':
      throw_ball_up(v);
      return true;
    case '/':
      drop_ball(v);
      return true;
    default:
      return false;
  }
}

bool throw_ball_up(Viewer& v) {
  if (v.scene.balls.empty()) return false;
  BallState& b = v.scene.world->get<BallState>(v.scene.balls[0]);
  b.velocity = glm::dvec3(0.0, 4.0, 0.0);
  b.resting = false;
  v.animating = true;
  v.message = "ball thrown up at 4 m/s";
  return true;
}

bool drop_ball(Viewer& v) {
  if (v.scene.balls.empty()) return false;
  BallState& b = v.scene.world->get<BallState>(v.scene.balls[0]);
  b.position.y = 1.5 + v.scene.world->get<RigidBall>(v.scene.balls[0]).radius;
  b.velocity = glm::dvec3(0.0);
  b.resting = false;
  v.message = "ball dropped from 1.5 m";
  return true;
}

bool key_down(Viewer& v, ViewerKey key, bool shift) {
  const ecs::Entity h = active_actor(v);
  if (h.is_null()) return false;
  const bool needs_ball = key == ViewerKey::space || key == ViewerKey::c || key == ViewerKey::b;
  if (needs_ball && v.scene.balls.empty()) {
    v.message = "there is no ball";
    return false;
  }
  try {
    const int i = v.active_human;
    const bool keys = key != ViewerKey::c && key != ViewerKey::b;
    const std::string note = keys ? take_over(v, i) : "";
    bool acted = true;
    switch (key) {
      case ViewerKey::up:
        v.sim->walk(h);
        v.message = "walking forwards";
        break;
      case ViewerKey::down:
        v.sim->walk_backward(h);
        v.message = "walking backwards";
        break;
      case ViewerKey::left:
      case ViewerKey::right: {
        const bool left = key == ViewerKey::left;
        if (shift) {
          v.sim->step_sideways(h, left ? Side::left : Side::right);
          v.message = left ? "side steps to the left" : "side steps to the right";
        } else {
          v.sim->turn(h, left ? kTurn : -kTurn);
          v.message = left ? "turning 45 degrees left" : "turning 45 degrees right";
        }
        break;
      }
      case ViewerKey::space:
        acted = grasp_or_drop(v, h);
        break;
      case ViewerKey::c:
        if (!v.scene.world->has<Agent>(h)) v.kick_only[i] = true;
        v.sim->kick(h, v.scene.balls[0]);
        v.message = "kick";
        break;
      case ViewerKey::b:
        if (v.kick_only[i]) remove_agent(v, i);  // to play, not to kick
        ensure_catch(v);
        rejoin(v, i);
        systems::request_chase(*v.scene.world, h);
        v.message = "following the ball";
        break;
    }
    v.message += note;
    if (acted) v.animating = true;
    return acted;
  } catch (const std::exception& e) {
    v.message = e.what();
    return false;
  }
}

void key_up(Viewer& v, ViewerKey key, bool) {
  if (!is_actor(v, v.active_human)) return;
  const ecs::Entity h = v.scene.humans[v.active_human];
  const Walker* walker = v.scene.world->try_get<Walker>(h);
  if (!walker) return;
  // Stop only the walk this key started, so releasing Up after pressing Down (or
  // Shift before the arrow) does what the keys still held ask for.
  WalkCommand started = WalkCommand::stop;
  switch (key) {
    case ViewerKey::up:
      started = WalkCommand::forward;
      break;
    case ViewerKey::down:
      started = WalkCommand::backward;
      break;
    case ViewerKey::left:
      started = WalkCommand::side_left;
      break;
    case ViewerKey::right:
      started = WalkCommand::side_right;
      break;
    default:
      return;
  }
  if (walker->command != started) return;
  v.sim->stop(h);
  v.message = "stopping";
}

void start_demo(Viewer& v) {
  for (int i = 0; i < 2 && i < static_cast<int>(v.kick_only.size()); ++i)
    if (v.kick_only[i]) remove_agent(v, i);
  ensure_catch(v);
  v.demo = true;
  v.animating = true;
  v.scene.mode = render::CameraMode::trace;
  follow_ball(v);
  v.message = "demo: the two humans play catch";
}

void drag(Viewer& v, float dx, float dy, int button) {
  if (button == 0) v.scene.camera.rotate(-dx * 0.01f, dy * 0.01f);
  if (button == 1) v.scene.camera.zoom(std::exp(dy * 0.01f));
}

void scroll(Viewer& v, float steps) { v.scene.camera.zoom(std::pow(0.9f, steps)); }

std::vector<std::string> part_names(const Viewer& v) {
  std::vector<std::string> out;
  if (v.active_human < 0 || v.active_human >= static_cast<int>(v.scene.humans.size())) return out;
  if (!v.scene.world->alive(v.scene.humans[v.active_human])) return out;  // a crowd's person who has left
  for (const JointDef& d : v.scene.world->get<Person>(v.scene.humans[v.active_human]).body->model.joints)
    out.push_back(d.name);
  return out;
}

void set_active_part(Viewer& v, int joint) {
  const auto names = part_names(v);
  if (joint < 0 || joint >= static_cast<int>(names.size()))
    throw std::out_of_range("no body part " + std::to_string(joint));
  v.active_joint = joint;
  v.message = "active part: " + names[joint];
}

void set_active_human(Viewer& v, int human) {
  if (human < 0 || human >= static_cast<int>(v.scene.humans.size()))
    throw std::out_of_range("no human " + std::to_string(human));
  v.active_human = human;
  v.active_joint = std::min(v.active_joint, static_cast<int>(part_names(v).size()) - 1);
}

std::string active_part_name(const Viewer& v) {
  const auto names = part_names(v);
  return v.active_joint >= 0 && v.active_joint < static_cast<int>(names.size()) ? names[v.active_joint] : "-";
}

void export_posture(const Viewer& v, const std::filesystem::path& path) {
  if (v.scene.humans.empty()) throw std::runtime_error("no human to export");
  const ecs::World& w = *v.scene.world;
  const Person& p = w.get<Person>(v.scene.humans[v.active_human]);
  Posture pos;
  pos.name = path.stem().string();
  for (std::size_t i = 0; i < p.joints.size(); ++i)
    pos.joints.push_back({p.body->model.joints[i].name, w.get<Joint>(p.joints[i]).angles});
  io::write_posture(pos, path);
}

void import_posture(Viewer& v, const std::filesystem::path& path) {
  if (v.scene.humans.empty()) throw std::runtime_error("no human to import into");
  const ecs::Entity h = v.scene.humans[v.active_human];
  const Posture pos = io::read_posture(path, &v.scene.world->get<Person>(h).body->model);
  apply_posture(*v.scene.world, h, pos);
  systems::update_skeletons(*v.scene.world);
  v.message = "imported " + path.filename().string();
}

void toggle_animation(Viewer& v) {
  v.animating = !v.animating;
  v.message = v.animating ? "animation started" : "animation stopped";
}

namespace {
// A human walked by the keys stops before a wall instead of walking through it: the
// walker takes a stop at the next footfall, so look a step and a half ahead.
void stop_at_walls(Viewer& v) {
  ecs::World& w = *v.scene.world;
  for (ecs::Entity h : v.scene.humans) {
    Walker* wk = w.try_get<Walker>(h);
    if (!wk || w.has<Agent>(h) || wk->command == WalkCommand::stop) continue;
    const RootTransform& r = w.get<RootTransform>(h);
    const glm::vec3 fwd(std::sin(r.heading), 0.0f, std::cos(r.heading)), left(fwd.z, 0.0f, -fwd.x);
    const glm::vec3 dir = wk->command == WalkCommand::forward     ? fwd
                          : wk->command == WalkCommand::backward  ? -fwd
                          : wk->command == WalkCommand::side_left ? left
                                                                  : -left;
    if (const auto wall = systems::wall_clearance(w, r.translation + dir * (1.5f * wk->step_length));
        wall && *wall < 0.3f) {
      systems::walk(w, h, WalkCommand::stop);
      v.message = "stopped at the wall";
    }
  }
}
}  // namespace

void tick(Viewer& v, double dt) {
  if (v.animating && v.scene.crowd) {
    v.time += dt;
    advance_crowd(v.scene, dt, v.crowd_carry);
    return;
  }
  if (!v.animating || !v.sim) return;
  v.time += dt;
  v.sim->scheduler().frame(*v.scene.world, dt);
  stop_at_walls(v);
  for (std::size_t i = 0; i < v.kick_only.size(); ++i) {
    const Agent* a = v.kick_only[i] ? v.scene.world->try_get<Agent>(v.scene.humans[i]) : nullptr;
    // The kick is over (request_kick set kicking at once): the keys have the human again.
    if (a && a->task != AgentTask::kicking) remove_agent(v, static_cast<int>(i));
  }
  if (v.demo) follow_ball(v);
}

void set_camera_mode(Viewer& v, render::CameraMode m) {
  v.scene.mode = m;
  v.message = std::string("view: ") + render::camera_mode_name(m);
}

render::View current_view(const Viewer& v, float aspect) {
  ecs::Entity h = v.scene.humans.empty() ? ecs::null_entity : v.scene.humans[v.active_human];
  if (v.demo && v.followed_human >= 0 && v.followed_human < static_cast<int>(v.scene.humans.size()))
    h = v.scene.humans[v.followed_human];
  return render::camera_view(v.scene.mode, v.scene.camera, *v.scene.world, h, aspect);
}

std::string status_line(const Viewer& v, double fps) {
  std::string doing;
  if (is_actor(v, v.active_human)) {
    const ecs::World& w = *v.scene.world;
    const ecs::Entity h = v.scene.humans[v.active_human];
    doing = std::string(" (") + systems::walk_state_name(v.sim->walk_state(h));
    if (const Agent* a = w.try_get<Agent>(h)) doing += std::string(", ") + agent_task_name(a->task);
    doing += ")";
  }
  std::string play;
  if (v.demo)
    if (const PlayStats* s = v.scene.world->try_resource<PlayStats>())
      play = " | throws " + std::to_string(s->throws) + ", catches " + std::to_string(s->catches);
  char buf[512];
  std::snprintf(buf, sizeof buf, "%.1f fps | %s | human %d/%zu%s | active: %s%s%s%s", fps,
                render::camera_mode_name(v.scene.mode), v.scene.humans.empty() ? 0 : v.active_human + 1,
                v.scene.humans.size(), doing.c_str(), active_part_name(v).c_str(), play.c_str(),
                v.message.empty() ? "" : " | ", v.message.c_str());
  return buf;
}

std::string about_text() {
  return "simhuman viewer\nA re-creation of \"Simulated Human\" (S. Vosinakis, University of Hull, 2000).\n"
         "\n"
         "Q/W, A/S, Z/X      rotate the active part about x, y, z (Edit | Change Active picks it)\n"
         "Up / Down          walk forwards / backwards while held\n"
         "Left / Right       turn 45 degrees left / right\n"
         "Shift+Left/Right   walk sideways left / right while held\n"
         "Space              grasp the ball with the nearer hand (or drop it)\n"
         "C                  kick the ball\n"
         "B                  follow and catch the ball, and throw it back\n"
         "' and /            throw the ball up / drop it\n"
         "Left drag          rotate the camera; right drag and the wheel zoom\n"
         "Edit | Demo        the two humans play catch, the Trace camera follows the ball's chaser";
}

}  // namespace simhuman::app
