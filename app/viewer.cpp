// The viewer's actions (see viewer.hpp).
#include "app/viewer.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "app/scene_world.hpp"
#include "components/joint.hpp"
#include "io/posture_file.hpp"
#include "systems/physics.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

namespace simhuman::app {

namespace {
Joint* active_joint(Viewer& v) {
  if (v.active_human < 0 || v.active_human >= static_cast<int>(v.scene.humans.size())) return nullptr;
  const Person& p = v.scene.world->get<Person>(v.scene.humans[v.active_human]);
  if (v.active_joint < 0 || v.active_joint >= static_cast<int>(p.joints.size())) return nullptr;
  return &v.scene.world->get<Joint>(p.joints[v.active_joint]);
}
}  // namespace

Viewer make_viewer(const std::filesystem::path& input) {
  Viewer v;
  v.scene = load_render_scene(input);
  v.message = "loaded " + input.filename().string();
  return v;
}

void open_file(Viewer& v, const std::filesystem::path& path) {
  RenderScene s = load_render_scene(path);  // throws before anything changes
  v.scene = std::move(s);
  v.active_human = 0;
  v.active_joint = 0;
  v.animating = false;
  v.message = "opened " + path.filename().string();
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
    case 'q': case 'Q': rotate_active(v, 0, -1); return true;
    case 'w': case 'W': rotate_active(v, 0, +1); return true;
    case 'a': case 'A': rotate_active(v, 1, -1); return true;
    case 's': case 'S': rotate_active(v, 1, +1); return true;
    case 'z': case 'Z': rotate_active(v, 2, -1); return true;
    case 'x': case 'X': rotate_active(v, 2, +1); return true;
    case '\'': throw_ball_up(v); return true;
    case '/': drop_ball(v); return true;
    default: return false;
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

void drag(Viewer& v, float dx, float dy, int button) {
  if (button == 0) v.scene.camera.rotate(-dx * 0.01f, dy * 0.01f);
  if (button == 1) v.scene.camera.zoom(std::exp(dy * 0.01f));
}

void scroll(Viewer& v, float steps) { v.scene.camera.zoom(std::pow(0.9f, steps)); }

std::vector<std::string> part_names(const Viewer& v) {
  std::vector<std::string> out;
  if (v.active_human < 0 || v.active_human >= static_cast<int>(v.scene.humans.size())) return out;
  for (const JointDef& d : v.scene.world->get<Person>(v.scene.humans[v.active_human]).body->model.joints)
    out.push_back(d.name);
  return out;
}

void set_active_part(Viewer& v, int joint) {
  const auto names = part_names(v);
  if (joint < 0 || joint >= static_cast<int>(names.size())) throw std::out_of_range("no body part " + std::to_string(joint));
  v.active_joint = joint;
  v.message = "active part: " + names[joint];
}

void set_active_human(Viewer& v, int human) {
  if (human < 0 || human >= static_cast<int>(v.scene.humans.size())) throw std::out_of_range("no human " + std::to_string(human));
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

void tick(Viewer& v, double dt) {
  if (!v.animating) return;
  v.time += dt;
  ecs::World& w = *v.scene.world;
  const float s = static_cast<float>(std::sin(2.0 * 3.14159265 * 0.8 * v.time));
  auto swing = [&](ecs::Entity person, const char* joint, glm::vec3 a) {
    const ecs::Entity j = systems::find_joint(w, person, joint);
    if (!j.is_null()) w.get<Joint>(j).set_angles(a);
  };
  for (ecs::Entity h : v.scene.humans) {
    swing(h, "Left_Thigh", {-0.35f * s, 0, 0});
    swing(h, "Right_Thigh", {0.35f * s, 0, 0});
    swing(h, "Left_Shin", {0.4f * std::max(0.0f, s), 0, 0});
    swing(h, "Right_Shin", {0.4f * std::max(0.0f, -s), 0, 0});
    swing(h, "Left_Shoulder", {0.3f * s, 0, 0});
    swing(h, "Right_Shoulder", {-0.3f * s, 0, 0});
  }
  for (int i = 0; i < 4; ++i) systems::step_physics(w, dt / 4);
  systems::update_skeletons(w);
}

void set_camera_mode(Viewer& v, render::CameraMode m) {
  v.scene.mode = m;
  v.message = std::string("view: ") + render::camera_mode_name(m);
}

render::View current_view(const Viewer& v, float aspect) {
  const ecs::Entity h = v.scene.humans.empty() ? ecs::null_entity : v.scene.humans[v.active_human];
  return render::camera_view(v.scene.mode, v.scene.camera, *v.scene.world, h, aspect);
}

std::string status_line(const Viewer& v, double fps) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.1f fps | %s | human %d/%zu | active: %s%s%s", fps, render::camera_mode_name(v.scene.mode),
                v.scene.humans.empty() ? 0 : v.active_human + 1, v.scene.humans.size(), active_part_name(v).c_str(),
                v.message.empty() ? "" : " | ", v.message.c_str());
  return buf;
}

std::string about_text() {
  return "simhuman viewer\nA re-creation of \"Simulated Human\" (S. Vosinakis, University of Hull, 2000).\n"
         "Q/W, A/S, Z/X rotate the active part about x, y, z; left-drag rotates the camera;\n"
         "right-drag and the wheel zoom.";
}

}  // namespace simhuman::app
