#include "io/posture_file.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

namespace simhuman::io {

namespace {

constexpr std::string_view header_word = "SIMHUMAN-POSTURE";

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

bool is_token(std::string_view s) {
  if (s.empty() || s.front() == '#') return false;
  for (char c : s)
    if (is_space(c)) return false;
  return true;
}

}  // namespace

Posture parse_posture(std::string_view text, std::string_view file_name, const BodyModel* body) {
  TextScanner sc(text, file_name);
  Posture p;
  auto line_of = [&](std::size_t off) { return std::to_string(sc.pos_at(off).line); };

  Token t = sc.next();
  if (t.text != header_word) sc.fail_expected(t, "the header 'SIMHUMAN-POSTURE 1'");
  Token version = sc.next_in_line();
  if (version.empty()) sc.fail_expected(version, "a format version after 'SIMHUMAN-POSTURE'", true);
  std::int64_t v = 0;
  if (parse_int(version.text, v, 0, 1'000'000) != NumberStatus::ok)
    sc.fail_expected(version, "a format version number after 'SIMHUMAN-POSTURE'");
  if (v != 1) sc.fail_expected(version, "format version 1 (the only one this reader knows)");
  if (!sc.at_line_end()) sc.fail_expected(sc.next_in_line(), "end of line after the header");

  bool have_name = false;
  std::size_t name_offset = 0;
  std::map<std::string, std::size_t, std::less<>> seen;
  for (;;) {
    t = sc.next();
    if (t.empty()) break;
    if (t.text == "NAME") {
      if (have_name)
        sc.fail(t.offset, "expected one NAME line, found a second one (first at line " + line_of(name_offset) + ")");
      if (!p.joints.empty())
        sc.fail(t.offset,
                "expected NAME before the first joint line, found it after line " + line_of(seen.begin()->second));
      Token name = sc.next_in_line();
      if (name.empty()) sc.fail_expected(name, "a posture name after NAME", true);
      if (!sc.at_line_end()) sc.fail_expected(sc.next_in_line(), "end of line after the posture name (one token)");
      p.name = std::string(name.text);
      have_name = true;
      name_offset = t.offset;
      continue;
    }
    if (t.text == header_word) sc.fail_expected(t, "a joint line or NAME (the header appears only once)");
    auto prev = seen.find(t.text);
    if (prev != seen.end())
      sc.fail(t.offset, "expected each joint once, found '" + std::string(t.text) + "' again (first at line " +
                            line_of(prev->second) + ")");
    if (body && body->joints.empty())
      sc.fail(t.offset, "expected a joint of body '" + body->name + "', found '" + std::string(t.text) +
                            "', but the body has no joints (a plain VRML model holds only meshes: load its joint "
                            "hierarchy file, the .dat, instead)");
    if (body && body->find_joint(t.text) < 0)
      sc.fail(t.offset,
              "expected a joint of body '" + body->name + "', found unknown joint '" + std::string(t.text) + "'");
    JointAngles ja;
    ja.joint = std::string(t.text);
    for (int i = 0; i < 3; ++i) {
      Token a = sc.next_in_line();
      std::string what = "3 angles (x y z, radians) after '" + ja.joint + "'";
      if (a.empty()) sc.fail_expected(a, what, true);
      float f = 0;
      switch (parse_float(a.text, f)) {
        case NumberStatus::ok:
          break;
        case NumberStatus::not_finite:
          sc.fail(a.offset, "expected a finite angle after '" + ja.joint + "', found " + sc.describe(a) +
                                " (NaN and infinity are not allowed)");
        case NumberStatus::out_of_range:
          sc.fail(a.offset, "expected an angle within float range after '" + ja.joint + "', found " + sc.describe(a));
        default:
          if (is_non_finite_word(a.text))
            sc.fail(a.offset, "expected a finite angle after '" + ja.joint + "', found " + sc.describe(a) +
                                  " (NaN and infinity are not allowed)");
          sc.fail_expected(a, "a number (angle in radians) after '" + ja.joint + "'");
      }
      ja.angles[i] = f;
    }
    if (!sc.at_line_end()) sc.fail_expected(sc.next_in_line(), "end of line after the 3 angles of '" + ja.joint + "'");
    seen.emplace(ja.joint, t.offset);
    p.joints.push_back(std::move(ja));
  }
  return p;
}

Posture read_posture(const std::filesystem::path& path, const BodyModel* body) {
  std::string text = read_text_file(path);
  return parse_posture(text, display_name(path), body);
}

std::string to_posture_text(const Posture& posture) {
  auto bad = [](const std::string& why) { throw std::invalid_argument("to_posture_text: " + why); };
  std::string out = "SIMHUMAN-POSTURE 1\n";
  if (!posture.name.empty()) {
    if (!is_token(posture.name)) bad("the posture name '" + posture.name + "' is not a single token");
    out += "NAME " + posture.name + "\n";
  }
  std::map<std::string_view, int> seen;
  for (const JointAngles& j : posture.joints) {
    if (!is_token(j.joint) || j.joint == "NAME" || j.joint == header_word)
      bad("the joint name '" + j.joint + "' cannot be written");
    if (!seen.emplace(j.joint, 0).second) bad("joint '" + j.joint + "' appears twice");
    out += j.joint;
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(j.angles[i])) bad("joint '" + j.joint + "' has a non-finite angle");
      out += ' ';
      append_float(out, j.angles[i]);
    }
    out += '\n';
  }
  return out;
}

void write_posture(const Posture& posture, const std::filesystem::path& path) {
  write_file_atomically(path, to_posture_text(posture));
}

}  // namespace simhuman::io
