// Scene files (see scene.hpp): nlohmann-json parses the syntax; a small scanner
// maps every value's JSON pointer to its line and column so semantic errors can
// point at the offending value.
#include "io/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "io/text_scanner.hpp"

namespace simhuman::io {

namespace {

using json = nlohmann::json;

struct Pos {
  int line = 1, column = 1;
};

// JSON pointer -> position of its value. The text is already known to be valid JSON.
class Locator {
 public:
  explicit Locator(std::string_view t) : t_(t) { value(""); }
  Pos at(const std::string& pointer) const {
    auto it = pos_.find(pointer);
    return it == pos_.end() ? Pos{} : it->second;
  }

 private:
  void ws() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r')) adv();
  }
  void adv() {
    if (t_[i_] == '\n') {
      ++line_;
      col_ = 1;
    } else if ((static_cast<unsigned char>(t_[i_]) & 0xC0) != 0x80) {
      ++col_;
    }
    ++i_;
  }
  std::string str() {  // at the opening quote; returns the raw contents (escapes kept)
    std::string s;
    adv();
    while (i_ < t_.size() && t_[i_] != '"') {
      if (t_[i_] == '\\') {
        s += t_[i_];
        adv();
      }
      if (i_ < t_.size()) {
        s += t_[i_];
        adv();
      }
    }
    if (i_ < t_.size()) adv();
    return s;
  }
  static std::string escape(const std::string& key) {  // RFC 6901
    std::string r;
    for (char c : key) r += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
    return r;
  }
  void value(const std::string& ptr) {
    ws();
    if (i_ >= t_.size()) return;
    pos_[ptr] = Pos{line_, col_};
    const char c = t_[i_];
    if (c == '{') {
      adv();
      ws();
      while (i_ < t_.size() && t_[i_] != '}') {
        const std::string key = str();
        ws();
        if (i_ < t_.size()) adv();  // ':'
        value(ptr + "/" + escape(key));
        ws();
        if (i_ < t_.size() && t_[i_] == ',') adv();
        ws();
      }
      if (i_ < t_.size()) adv();
    } else if (c == '[') {
      adv();
      ws();
      for (int k = 0; i_ < t_.size() && t_[i_] != ']'; ++k) {
        value(ptr + "/" + std::to_string(k));
        ws();
        if (i_ < t_.size() && t_[i_] == ',') adv();
        ws();
      }
      if (i_ < t_.size()) adv();
    } else if (c == '"') {
      str();
    } else {
      while (i_ < t_.size() && t_[i_] != ',' && t_[i_] != '}' && t_[i_] != ']' && t_[i_] != ' ' && t_[i_] != '\n' &&
             t_[i_] != '\r' && t_[i_] != '\t')
        adv();
    }
  }
  std::string_view t_;
  std::size_t i_ = 0;
  int line_ = 1, col_ = 1;
  std::map<std::string, Pos> pos_;
};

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

class Reader {
 public:
  Reader(std::string_view text, std::string_view file, std::filesystem::path base)
      : file_(file), loc_(text), base_(std::move(base)) {}

  [[noreturn]] void fail(const std::string& ptr, const std::string& what) const {
    const Pos p = loc_.at(ptr);
    throw ParseError(file_, p.line, p.column, field_name(ptr) + ": " + what);
  }
  SceneField field(const std::string& ptr) const {
    const Pos p = loc_.at(ptr);
    return SceneField{file_, p.line, p.column, field_name(ptr)};
  }
  /// A JSON pointer as a field name: "/humans/0/model" -> "humans[0].model",
  /// "" -> "scene".
  static std::string field_name(const std::string& ptr) {
    if (ptr.empty()) return "scene";
    std::string out;
    std::size_t i = 1;
    while (i <= ptr.size()) {
      const std::size_t j = std::min(ptr.find('/', i), ptr.size());
      std::string seg;  // RFC 6901 unescape: ~1 is '/', ~0 is '~'
      for (std::size_t k = i; k < j; ++k) {
        if (ptr[k] == '~' && k + 1 < j) {
          seg += ptr[k + 1] == '1' ? '/' : '~';
          ++k;
        } else {
          seg += ptr[k];
        }
      }
      const bool index = !seg.empty() && seg.find_first_not_of("0123456789") == std::string::npos && !out.empty();
      out += index ? "[" + seg + "]" : (out.empty() ? "" : ".") + seg;
      i = j + 1;
    }
    return out;
  }
  static std::string kind(const json& v) {
    return v.is_null()      ? "null"
           : v.is_boolean() ? "a boolean"
           : v.is_number()  ? "a number"
           : v.is_string()  ? "a string"
           : v.is_array()   ? "an array"
                            : "an object";
  }
  void keys(const json& obj, const std::string& ptr, std::initializer_list<const char*> allowed) const {
    if (!obj.is_object()) fail(ptr, "expected an object, found " + kind(obj));
    const std::set<std::string> ok(allowed.begin(), allowed.end());
    for (auto it = obj.begin(); it != obj.end(); ++it)
      if (!ok.count(it.key())) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(ptr + "/" + it.key(), "unknown key '" + it.key() + "' (expected one of: " + list + ")");
      }
  }
  double number(const json& obj, const std::string& ptr, const char* key, double fallback, double lo, double hi) const {
    if (!obj.contains(key)) return fallback;
    const json& v = obj[key];
    const std::string p = ptr + "/" + key;
    if (!v.is_number()) fail(p, std::string("expected a number, found ") + kind(v));
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < lo || d > hi) {
      std::ostringstream os;
      os << "expected a number in [" << lo << ", " << hi << "], found " << d;
      fail(p, os.str());
    }
    return d;
  }
  glm::dvec3 vec3(const json& obj, const std::string& ptr, const char* key, glm::dvec3 fallback,
                  double limit = 1e6) const {
    if (!obj.contains(key)) return fallback;
    const json& v = obj[key];
    const std::string p = ptr + "/" + key;
    if (!v.is_array() || v.size() != 3) fail(p, "expected an array of three numbers, found " + kind(v));
    glm::dvec3 r;
    for (int i = 0; i < 3; ++i) {
      const json& e = v[static_cast<std::size_t>(i)];
      if (!e.is_number() || !std::isfinite(e.get<double>()) || std::abs(e.get<double>()) > limit)
        fail(p + "/" + std::to_string(i), "expected a finite number");
      r[i] = e.get<double>();
    }
    return r;
  }
  std::string string(const json& obj, const std::string& ptr, const char* key, std::string fallback) const {
    if (!obj.contains(key)) return fallback;
    const json& v = obj[key];
    if (!v.is_string()) fail(ptr + "/" + key, std::string("expected a string, found ") + kind(v));
    return v.get<std::string>();
  }
  std::filesystem::path path(const json& obj, const std::string& ptr, const char* key) const {
    const std::string s = string(obj, ptr, key, "");
    if (s.empty()) return {};
    const std::filesystem::path p(s);
    return p.is_absolute() ? p : base_ / p;
  }
  const json& array(const json& root, const char* key) const {
    static const json empty = json::array();
    if (!root.contains(key)) return empty;
    const json& v = root[key];
    if (!v.is_array()) fail(std::string("/") + key, std::string("expected an array, found ") + kind(v));
    return v;
  }

  std::string file_;
  Locator loc_;
  std::filesystem::path base_;
};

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
  r.keys(root, "", {"room", "physics", "humans", "balls", "lights", "camera"});
  Scene s;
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
