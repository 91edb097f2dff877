// Scene files (see scene.hpp): nlohmann-json parses the syntax; a small scanner
// (io/scene_detail.hpp) maps every value's JSON pointer to its line and column so
// semantic errors can point at the offending value. The crowd's "plan" and "crowd"
// objects are read in io/scene_plan.cpp.
#include "io/scene.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/scene_detail.hpp"
#include "io/text_scanner.hpp"

namespace simhuman::io {

namespace {

using scene_detail::json;
using scene_detail::Pos;
using scene_detail::Reader;

// Line and column of a byte offset.
Pos pos_of(std::string_view t, std::size_t offset) {
  Pos p;
  for (std::size_t i = 0; i < offset && i < t.size(); ++i) {
    if (t[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else if ((static_cast<unsigned char>(t[i]) & 0xC0) != 0x80) {
      ++p.column;
    }
  }
  return p;
}

// Position of the first number literal that does not fit a double (else 1:1).
Pos first_overflowing_number(std::string_view t) {
  bool in_string = false;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t j = i;
      while (j < t.size() && std::string_view("+-.eE0123456789").find(t[j]) != std::string_view::npos) ++j;
      const std::string lit(t.substr(i, j - i));
      if (!std::isfinite(std::strtod(lit.c_str(), nullptr))) return pos_of(t, i);
      i = j - 1;
    }
  }
  return Pos{};
}

}  // namespace

Scene parse_scene(std::string_view text, std::string_view file_name, const std::filesystem::path& base_dir) {
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    const Pos p = pos_of(text, e.byte > 0 ? e.byte - 1 : 0);  // e.byte counts from 1
    std::string what = e.what();
    if (auto k = what.find("syntax error"); k != std::string::npos) what = what.substr(k);
    throw ParseError(std::string(file_name), p.line, p.column, "invalid JSON: " + what);
  } catch (const json::exception& e) {
    // Valid syntax the parser still refuses, such as a number too large for a
    // double (1e400): point at the first number that overflows, if any.
    const Pos p = first_overflowing_number(text);
    throw ParseError(std::string(file_name), p.line, p.column, std::string("invalid JSON value: ") + e.what());
  }
  const Reader r(text, file_name, base_dir);
  r.keys(root, "", {"description", "room", "physics", "humans", "balls", "lights", "camera", "plan", "crowd"});
  Scene s;
  s.description = r.string(root, "", "description", "");
  if (root.contains("room")) {
    const json& o = root["room"];
    r.keys(o, "/room", {"half_x", "half_z", "height", "restitution", "friction"});
    s.room.half_x = r.number(o, "/room", "half_x", s.room.half_x, 0.5, 1e4);
    s.room.half_z = r.number(o, "/room", "half_z", s.room.half_z, 0.5, 1e4);
    s.room.height = r.number(o, "/room", "height", s.room.height, 0.5, 1e4);
    s.room.restitution = r.number(o, "/room", "restitution", s.room.restitution, 0, 1);
    s.room.friction = r.number(o, "/room", "friction", s.room.friction, 0, 10);
  }
  if (root.contains("physics")) {
    const json& o = root["physics"];
    r.keys(o, "/physics", {"gravity", "air_density", "limb_restitution"});
    s.physics.gravity = r.vec3(o, "/physics", "gravity", s.physics.gravity, 1e3);
    s.physics.air_density = r.number(o, "/physics", "air_density", 0, 0, 1e4);
    s.physics.limb_restitution = r.number(o, "/physics", "limb_restitution", s.physics.limb_restitution, 0, 1);
  }
  const json& humans = r.array(root, "humans");
  for (std::size_t i = 0; i < humans.size(); ++i) {
    const std::string p = "/humans/" + std::to_string(i);
    const json& o = humans[i];
    r.keys(o, p, {"model", "name", "position", "heading", "posture"});
    SceneHuman h;
    if (!o.contains("model")) r.fail(p, "a human needs a \"model\" (a .dat or .wrl file)");
    h.model = r.path(o, p, "model");
    if (h.model.empty()) r.fail(p + "/model", "expected a file name");
    h.name = r.string(o, p, "name", "human" + std::to_string(i));
    const glm::dvec3 pos = r.vec3(o, p, "position", glm::dvec3(0.0));
    if (std::abs(pos.x) > s.room.half_x || std::abs(pos.z) > s.room.half_z)
      r.fail(p + "/position", "expected a position inside the room (|x| <= half_x, |z| <= half_z)");
    h.position = glm::vec3(pos);
    h.heading = static_cast<float>(r.number(o, p, "heading", 0, -1e3, 1e3));
    h.posture = r.path(o, p, "posture");
    h.model_field = r.field(p + "/model");
    if (!h.posture.empty()) h.posture_field = r.field(p + "/posture");
    s.humans.push_back(std::move(h));
  }
  const json& balls = r.array(root, "balls");
  for (std::size_t i = 0; i < balls.size(); ++i) {
    const std::string p = "/balls/" + std::to_string(i);
    const json& o = balls[i];
    r.keys(o, p, {"position", "velocity", "radius", "mass", "restitution", "sliding_friction", "rolling_friction"});
    SceneBall b;
    b.position = r.vec3(o, p, "position", b.position);
    b.velocity = r.vec3(o, p, "velocity", b.velocity, 1e4);
    b.radius = r.number(o, p, "radius", b.radius, 1e-3, 10);
    b.mass = r.number(o, p, "mass", b.mass, 1e-6, 1e6);
    b.restitution = r.number(o, p, "restitution", b.restitution, 0, 1);
    b.sliding_friction = r.number(o, p, "sliding_friction", b.sliding_friction, 0, 10);
    b.rolling_friction = r.number(o, p, "rolling_friction", b.rolling_friction, 0, 10);
    if (b.position.y < b.radius || std::abs(b.position.x) > s.room.half_x - b.radius ||
        std::abs(b.position.z) > s.room.half_z - b.radius)
      r.fail(p + "/position", "expected a ball centre inside the room, at least one radius from the floor and walls");
    s.balls.push_back(b);
  }
  const json& lights = r.array(root, "lights");
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const std::string p = "/lights/" + std::to_string(i);
    const json& o = lights[i];
    r.keys(o, p, {"position", "color", "intensity"});
    SceneLight l;
    l.position = glm::vec3(r.vec3(o, p, "position", glm::dvec3(l.position)));
    l.color = glm::vec3(r.vec3(o, p, "color", glm::dvec3(l.color), 100));
    l.intensity = static_cast<float>(r.number(o, p, "intensity", l.intensity, 0, 1e3));
    s.lights.push_back(l);
  }
  if (root.contains("camera")) {
    const json& o = root["camera"];
    r.keys(o, "/camera", {"mode", "target", "distance", "yaw", "pitch", "fov"});
    s.camera.mode = r.string(o, "/camera", "mode", s.camera.mode);
    if (s.camera.mode != "standard" && s.camera.mode != "trace" && s.camera.mode != "eye" && s.camera.mode != "debug")
      r.fail("/camera/mode", "expected one of standard, trace, eye, debug; found '" + s.camera.mode + "'");
    s.camera.target = glm::vec3(r.vec3(o, "/camera", "target", glm::dvec3(s.camera.target)));
    s.camera.distance = static_cast<float>(r.number(o, "/camera", "distance", s.camera.distance, 0.1, 1e4));
    s.camera.yaw = static_cast<float>(r.number(o, "/camera", "yaw", s.camera.yaw, -1e3, 1e3));
    s.camera.pitch = static_cast<float>(r.number(o, "/camera", "pitch", s.camera.pitch, -1.55, 1.55));
    s.camera.fov = static_cast<float>(r.number(o, "/camera", "fov", s.camera.fov, 0.05, 3.0));
  }
  scene_detail::read_plan_and_crowd(r, root, s);
  return s;
}

std::string SceneField::where() const {
  return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + name;
}

void rethrow_in_scene(const SceneField& field) {
  if (field.name.empty()) throw;  // not from a scene file
  try {
    throw;
  } catch (const FileError& e) {
    throw FileError(field.where() + ": " + e.what());
  } catch (const ParseError& e) {
    throw ParseError(field.file, field.line, field.column, field.name + ": " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(field.where() + ": " + e.what());
  }
}

Scene read_scene(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError("cannot open scene file '" + display_name(path) + "'");
  std::ostringstream os;
  os << in.rdbuf();
  Scene s = parse_scene(os.str(), path.string(), path.parent_path());
  s.file = path;
  return s;
}

}  // namespace simhuman::io
