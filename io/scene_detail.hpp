// Internals of the scene reader shared by io/scene.cpp (the room, humans, balls,
// lights, camera) and io/scene_plan.cpp (the crowd's "plan" and "crowd" objects):
// the map from every value's JSON pointer to its line and column, and Reader, the
// typed getters that fail with a located ParseError. Not part of the public API.
#pragma once
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "io/scene.hpp"
#include "io/text_scanner.hpp"

namespace simhuman::io::scene_detail {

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
  const json& array(const json& root, const char* key) const { return array(root, "", key); }
  /// obj[key] as an array (an empty one when absent); ptr is obj's pointer.
  const json& array(const json& obj, const std::string& ptr, const char* key) const {
    static const json empty = json::array();
    if (!obj.contains(key)) return empty;
    const json& v = obj[key];
    if (!v.is_array()) fail(ptr + "/" + key, std::string("expected an array, found ") + kind(v));
    return v;
  }

  std::string file_;
  Locator loc_;
  std::filesystem::path base_;
};

/// Reads root["plan"] into s.plan (after s.room) and root["crowd"] into s.crowd
/// (after the plan: camera_follow is checked against the plan's people); see
/// docs/crowds.md. Absent objects leave the defaults (an empty plan).
void read_plan_and_crowd(const Reader& r, const json& root, Scene& s);

}  // namespace simhuman::io::scene_detail
