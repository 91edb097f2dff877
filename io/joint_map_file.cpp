#include "io/joint_map_file.hpp"

#include <map>
#include <stdexcept>

namespace simhuman::io {

std::vector<JointMapEntry> parse_joint_map(std::string_view text, std::string_view file_name, const BodyModel* body,
                                           const BvhMotion* capture) {
  TextScanner sc(text, file_name);
  auto line_of = [&](std::size_t off) { return std::to_string(sc.pos_at(off).line); };
  Token t = sc.next();
  if (t.text != "SIMHUMAN-JOINTMAP") sc.fail_expected(t, "the header 'SIMHUMAN-JOINTMAP 1'");
  const Token version = sc.next_in_line();
  std::int64_t v = 0;
  if (version.empty() || parse_int(version.text, v, 0, 1'000'000) != NumberStatus::ok || v != 1)
    sc.fail_expected(version, "format version 1 after 'SIMHUMAN-JOINTMAP'", version.empty());
  if (!sc.at_line_end()) sc.fail_expected(sc.next_in_line(), "end of line after the header");

  std::vector<JointMapEntry> out;
  std::map<std::string, std::size_t, std::less<>> bodies, captures;
  for (;;) {
    t = sc.next();
    if (t.empty()) break;
    const std::string name(t.text);
    if (name == "-") sc.fail_expected(t, "a body joint's name ('-' stands only for a missing capture joint)");
    if (const auto it = bodies.find(name); it != bodies.end())
      sc.fail(t.offset,
              "expected each body joint once, found '" + name + "' again (first at line " + line_of(it->second) + ")");
    if (body && body->find_joint(name) < 0)
      sc.fail(t.offset, "expected a joint of body '" + body->name + "', found unknown joint '" + name + "'");
    const Token c = sc.next_in_line();
    if (c.empty()) sc.fail_expected(c, "the capture joint (or '-') after body joint '" + name + "'", true);
    std::string cap = c.text == "-" ? std::string() : std::string(c.text);
    if (!cap.empty()) {
      if (const auto it = captures.find(cap); it != captures.end())
        sc.fail(c.offset, "expected each capture joint once, found '" + cap + "' again (first at line " +
                              line_of(it->second) + ")");
      if (capture && capture->find_joint(cap) < 0)
        sc.fail(c.offset, "expected a joint of the capture, found unknown joint '" + cap + "'");
      captures.emplace(cap, c.offset);
    }
    if (!sc.at_line_end())
      sc.fail_expected(sc.next_in_line(),
                       "end of line after '" + name + " " + std::string(c.text) + "' (one pair a line)");
    bodies.emplace(name, t.offset);
    out.push_back({name, std::move(cap)});
  }
  return out;
}

std::vector<JointMapEntry> read_joint_map(const std::filesystem::path& path, const BodyModel* body,
                                          const BvhMotion* capture) {
  return parse_joint_map(read_text_file(path), display_name(path), body, capture);
}

std::string to_joint_map_text(const std::vector<JointMapEntry>& map) {
  std::string out = "SIMHUMAN-JOINTMAP 1\n";
  for (const JointMapEntry& e : map) {
    for (const std::string* s : {&e.body, &e.capture})
      for (char ch : *s)
        if (ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\f' || ch == '\v' || s->front() == '#')
          throw std::invalid_argument("to_joint_map_text: name '" + *s + "' is not one word");
    if (e.body.empty() || e.body == "-" || e.capture == "-")
      throw std::invalid_argument("to_joint_map_text: an empty body joint name");
    out += e.body + ' ' + (e.capture.empty() ? std::string("-") : e.capture) + '\n';
  }
  return out;
}

}  // namespace simhuman::io
