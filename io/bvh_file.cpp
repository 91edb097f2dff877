// BVH reading and writing (io/bvh_file.hpp). The hierarchy is parsed with an
// explicit stack of open blocks rather than by recursion, so a hostile file nested
// a million deep costs memory in proportion to its size, not the call stack.
#include "io/bvh_file.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace simhuman::io {

namespace {

constexpr std::size_t kMaxJoints = 65535;
constexpr std::int64_t kMaxFrames = 100'000'000;

constexpr std::array<const char*, 6> kChannelNames{"Xposition", "Yposition", "Zposition",
                                                   "Xrotation", "Yrotation", "Zrotation"};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

int channel_of(std::string_view word) {
  for (std::size_t i = 0; i < kChannelNames.size(); ++i)
    if (iequals(word, kChannelNames[i])) return static_cast<int>(i);
  return -1;
}

std::string in_quotes(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '\'';
  out.append(s);
  out += '\'';
  return out;
}

// One block being read: a joint's (ROOT / JOINT) or an End Site's.
struct Open {
  int joint = 0;  // the joint, or for an End Site the joint it ends
  bool end_site = false;
  bool offset = false;    // OFFSET seen
  bool channels = false;  // CHANNELS seen
  bool children = false;  // a JOINT or End Site seen
  glm::vec3 value{0.0f};  // the OFFSET
};

float read_number(TextScanner& s, const std::string& what) {
  const Token t = s.next_in_line();
  if (t.empty()) s.fail_expected(t, what, true);
  float f = 0;
  switch (parse_float(t.text, f)) {
    case NumberStatus::ok:
      return f;
    case NumberStatus::not_finite:
      s.fail_expected(t, what + " (a finite number)");
    case NumberStatus::out_of_range:
      s.fail_expected(t, what + " (within the range of a float)");
    case NumberStatus::not_a_number:
      break;
  }
  s.fail_expected(t, what);
}

void append_double(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

bool is_token(std::string_view s) {
  if (s.empty() || s.front() == '#') return false;
  for (char c : s)
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || c == '{' || c == '}' || c == '[' ||
        c == ']' || c == '"')
      return false;
  return true;
}

// The reader: the hierarchy block by block off an explicit stack, then the motion.
class BvhParser {
 public:
  BvhParser(std::string_view text, std::string_view file_name)
      : text_(text), file_(file_name), s_(text, file_name, options()) {}

  BvhFile parse() {
    Token t = s_.next();
    if (!iequals(t.text, "HIERARCHY")) s_.fail_expected(t, "'HIERARCHY' (the first word of a BVH file)");
    t = s_.next();
    if (!iequals(t.text, "ROOT")) s_.fail_expected(t, "'ROOT' and the root joint's name after HIERARCHY");
    open_joint(-1, t);
    while (!stack_.empty()) block_item();
    t = s_.next();
    if (iequals(t.text, "ROOT"))
      s_.fail_expected(t, "MOTION after the hierarchy (this reader takes one skeleton, one ROOT, per file)");
    if (!iequals(t.text, "MOTION")) s_.fail_expected(t, "MOTION after the hierarchy");
    motion_header();
    frames();
    return std::move(out_);
  }

 private:
  static ScanOptions options() {
    ScanOptions opt;
    opt.vrml_punctuation = true;  // braces are tokens even when written against a word
    return opt;
  }
  BvhMotion& m() { return out_.motion; }
  std::string line_of(std::size_t offset) const { return std::to_string(s_.pos_at(offset).line); }

  void open_joint(int parent, const Token& keyword) {
    const Token name = s_.next_in_line();
    if (name.empty() || name.text == "{" || name.text == "}")
      s_.fail_expected(name, "a joint name after " + std::string(keyword.text), name.empty());
    if (m().joints.size() >= kMaxJoints)
      s_.fail(name.offset, "expected at most " + std::to_string(kMaxJoints) + " joints, found more");
    const auto [it, fresh] = names_.emplace(std::string(name.text), name.offset);
    if (!fresh)
      s_.fail(name.offset, "expected a joint name used once, found " + in_quotes(name.text) + " again (first at line " +
                               line_of(it->second) + ")");
    BvhJoint j;
    j.name = std::string(name.text);
    j.parent = parent;
    j.first_channel = m().channels;
    m().joints.push_back(std::move(j));
    const Token brace = s_.next();
    if (brace.text != "{") s_.fail_expected(brace, "'{' opening joint " + in_quotes(name.text));
    stack_.push_back(Open{static_cast<int>(m().joints.size() - 1)});
  }

  // One item of the innermost open block: OFFSET, CHANNELS, JOINT, End Site or '}'.
  void block_item() {
    const Token k = s_.next();
    Open& top = stack_.back();
    const std::string where = (top.end_site ? "the End Site of joint " : "joint ") +
                              in_quotes(m().joints[top.joint].name);
    if (k.empty()) s_.fail_expected(k, "'}' closing " + where + " (the file ends inside the hierarchy)");
    if (iequals(k.text, "OFFSET")) {
      offset(k, top, where);
    } else if (iequals(k.text, "CHANNELS")) {
      channels(k, top, where);
    } else if (iequals(k.text, "JOINT") || iequals(k.text, "End")) {
      if (top.end_site) s_.fail_expected(k, "OFFSET or '}' in " + where + " (an End Site has no children)");
      if (!top.offset) s_.fail_expected(k, "OFFSET before the children of " + where);
      top.children = true;
      if (iequals(k.text, "JOINT"))
        open_joint(top.joint, k);
      else
        end_site(k, top.joint, where);
    } else if (k.text == "}") {
      if (!top.offset) s_.fail_expected(k, "OFFSET in " + where);
      if (top.end_site) m().joints[static_cast<std::size_t>(top.joint)].end_site = top.value;
      stack_.pop_back();
    } else if (iequals(k.text, "ROOT")) {
      s_.fail_expected(k, "one ROOT inside the hierarchy (OFFSET, CHANNELS, JOINT, End Site or '}' in " + where + ")");
    } else {
      s_.fail_expected(k, "OFFSET, CHANNELS, JOINT, End Site or '}' in " + where);
    }
  }

  void offset(const Token& k, Open& top, const std::string& where) {
    if (top.children) s_.fail_expected(k, "OFFSET before the children of " + where);
    glm::vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = read_number(s_, "3 numbers (x y z) after OFFSET in " + where);
    if (top.offset) {
      if (v != top.value)
        s_.fail(k.offset, "expected one OFFSET in " + where + ", found a second one with another value");
      out_.warnings.push_back(std::string(file_) + ":" + line_of(k.offset) + ": " + where +
                              " states its OFFSET twice (the same value; the repeat is ignored)");
    }
    top.offset = true;
    top.value = v;
    if (!top.end_site) m().joints[static_cast<std::size_t>(top.joint)].offset = v;
  }

  void channels(const Token& k, Open& top, const std::string& where) {
    if (top.end_site) s_.fail_expected(k, "OFFSET or '}' in " + where + " (an End Site has no channels)");
    if (top.channels) s_.fail_expected(k, "one CHANNELS line in " + where);
    if (top.children) s_.fail_expected(k, "CHANNELS before the children of " + where);
    const Token count = s_.next_in_line();
    std::int64_t n = 0;
    if (count.empty()) s_.fail_expected(count, "a channel count (0 to 6) after CHANNELS", true);
    if (parse_int(count.text, n, 0, 6) != NumberStatus::ok)
      s_.fail_expected(count, "a channel count (0 to 6) after CHANNELS");
    BvhJoint& j = m().joints[static_cast<std::size_t>(top.joint)];
    for (std::int64_t i = 0; i < n; ++i) {
      const Token c = s_.next_in_line();
      const std::string what = std::to_string(n) + " channel names (Xposition, Yposition, Zposition, Xrotation, " +
                               "Yrotation or Zrotation) after 'CHANNELS " + std::to_string(n) + "'";
      if (c.empty()) s_.fail_expected(c, what, true);
      const int ch = channel_of(c.text);
      if (ch < 0) s_.fail_expected(c, what);
      if (std::find(j.channels.begin(), j.channels.end(), static_cast<BvhChannel>(ch)) != j.channels.end())
        s_.fail_expected(c, "each channel once in " + where);
      j.channels.push_back(static_cast<BvhChannel>(ch));
    }
    if (!s_.at_line_end())
      s_.fail_expected(s_.next_in_line(), "end of line after the " + std::to_string(n) + " channels of " + where);
    top.channels = true;
    j.first_channel = m().channels;
    m().channels += static_cast<std::uint32_t>(n);
  }

  void end_site(const Token& k, int joint, const std::string& where) {
    const Token site = s_.next_in_line();
    if (!iequals(site.text, "Site")) s_.fail_expected(site, "'Site' after 'End'", site.empty());
    BvhJoint& j = m().joints[static_cast<std::size_t>(joint)];
    if (j.has_end_site) s_.fail_expected(k, "one End Site in " + where);
    j.has_end_site = true;
    const Token brace = s_.next();
    if (brace.text != "{") s_.fail_expected(brace, "'{' opening the End Site of joint " + in_quotes(j.name));
    stack_.push_back(Open{joint, true});
  }

  // "Frames: N" (also "Frames:N" and "Frames : N"), then "Frame Time: T".
  void motion_header() {
    Token t = s_.next();
    std::string_view number;
    std::size_t number_at = 0;
    if (t.text.size() > 7 && iequals(t.text.substr(0, 7), "Frames:")) {
      number = t.text.substr(7);
      number_at = t.offset + 7;
    } else {
      if (iequals(t.text, "Frames")) {
        const Token colon = s_.next_in_line();
        if (colon.text != ":") s_.fail_expected(colon, "':' after Frames", colon.empty());
      } else if (!iequals(t.text, "Frames:")) {
        s_.fail_expected(t, "'Frames:' and the frame count after MOTION");
      }
      const Token n = s_.next_in_line();
      if (n.empty()) s_.fail_expected(n, "the frame count after 'Frames:'", true);
      number = n.text;
      number_at = n.offset;
    }
    if (parse_int(number, frames_, 0, kMaxFrames) != NumberStatus::ok)
      s_.fail(number_at, "expected the frame count after 'Frames:' (a whole number 0 to " + std::to_string(kMaxFrames) +
                             "), found " + in_quotes(number));
    frames_at_ = t.offset;

    t = s_.next();
    if (!iequals(t.text, "Frame")) s_.fail_expected(t, "'Frame Time:' after the frame count");
    t = s_.next_in_line();
    if (iequals(t.text, "Time")) {
      const Token colon = s_.next_in_line();
      if (colon.text != ":") s_.fail_expected(colon, "':' after 'Frame Time'", colon.empty());
    } else if (!iequals(t.text, "Time:")) {
      s_.fail_expected(t, "'Time:' after 'Frame'", t.empty());
    }
    const Token ft = s_.next_in_line();
    double v = 0;
    if (ft.empty()) s_.fail_expected(ft, "the seconds per frame after 'Frame Time:'", true);
    if (parse_double(ft.text, v) != NumberStatus::ok || !(v > 0))
      s_.fail_expected(ft, "the seconds per frame after 'Frame Time:' (a finite number > 0)");
    m().frame_time = v;
    if (m().channels == 0 && frames_ > 0)
      s_.fail(frames_at_, "expected channels in the hierarchy for the " + std::to_string(frames_) +
                              " frames 'Frames:' announces, found none (no joint has a CHANNELS line)");
  }

  // One line per frame, one value per channel, as many as Frames says.
  void frames() {
    BvhMotion& mo = m();
    mo.frames = static_cast<std::uint32_t>(frames_);
    // Reserve no more than the text could hold (two bytes a value at the least).
    mo.values.reserve(std::min<std::size_t>(static_cast<std::size_t>(frames_) * mo.channels, text_.size() / 2 + 1));
    for (std::int64_t f = 0; f < frames_; ++f) {
      const Token first = s_.next();
      if (first.empty())
        s_.fail(first.offset, "expected " + std::to_string(frames_) + " frames ('Frames:' on line " +
                                  line_of(frames_at_) + "), found " + std::to_string(f) + ": the file ends there");
      const std::string which = "frame " + std::to_string(f + 1);
      std::uint32_t count = 0;
      for (Token v = first; !v.empty(); v = s_.next_in_line()) {
        float x = 0;
        if (count == mo.channels)
          s_.fail(v.offset, "expected " + std::to_string(mo.channels) + " values on the line of " + which +
                                " (one per channel of the hierarchy), found more");
        const NumberStatus st = parse_float(v.text, x);
        if (st != NumberStatus::ok)
          s_.fail_expected(v, "a channel value of " + which +
                                  (st == NumberStatus::not_a_number ? "" : " (a finite number within float range)"));
        mo.values.push_back(x);
        ++count;
      }
      if (count != mo.channels)
        s_.fail(first.offset, "expected " + std::to_string(mo.channels) + " values on the line of " + which +
                                  " (one per channel of the hierarchy), found " + std::to_string(count));
    }
    const Token t = s_.next();
    if (!t.empty())
      s_.fail_expected(t, "the end of the file after the " + std::to_string(frames_) + " frames 'Frames:' on line " +
                              line_of(frames_at_) + " announces");
  }

  std::string_view text_, file_;
  TextScanner s_;
  BvhFile out_;
  std::unordered_map<std::string, std::size_t> names_;  // name -> the offset it was declared at
  std::vector<Open> stack_;
  std::int64_t frames_ = 0;
  std::size_t frames_at_ = 0;
};

}  // namespace

const char* bvh_channel_name(BvhChannel c) { return kChannelNames[static_cast<std::size_t>(c)]; }

BvhFile parse_bvh(std::string_view text, std::string_view file_name) { return BvhParser(text, file_name).parse(); }

BvhFile read_bvh(const std::filesystem::path& path) { return parse_bvh(read_text_file(path), display_name(path)); }

namespace {

// Checks that the motion would read back as it is; returns each joint's children.
std::vector<std::vector<std::size_t>> writable_children(const BvhMotion& m) {
  if (m.joints.empty()) throw std::invalid_argument("to_bvh_text: the motion has no joints");
  std::uint32_t channel = 0;
  std::vector<std::vector<std::size_t>> children(m.joints.size());
  for (std::size_t i = 0; i < m.joints.size(); ++i) {
    const BvhJoint& j = m.joints[i];
    if (!is_token(j.name)) throw std::invalid_argument("to_bvh_text: joint name '" + j.name + "' is not one word");
    if ((i == 0) != (j.parent < 0) || j.parent >= static_cast<int>(i))
      throw std::invalid_argument("to_bvh_text: joint '" + j.name +
                                  "' has its parent after it (expected the root first, parents before children)");
    if (j.first_channel != channel || j.channels.size() > 6)
      throw std::invalid_argument("to_bvh_text: joint '" + j.name + "' has its channels out of step");
    channel += static_cast<std::uint32_t>(j.channels.size());
    if (j.parent >= 0) children[static_cast<std::size_t>(j.parent)].push_back(i);
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(j.offset[a]) || !std::isfinite(j.end_site[a]))
        throw std::invalid_argument("to_bvh_text: joint '" + j.name + "' has a non-finite offset");
  }
  if (channel != m.channels) throw std::invalid_argument("to_bvh_text: the joints' channels do not add up to channels");
  if (m.values.size() != std::size_t{m.frames} * m.channels)
    throw std::invalid_argument("to_bvh_text: expected frames × channels values, found " +
                                std::to_string(m.values.size()));
  if (!(m.frame_time > 0) || !std::isfinite(m.frame_time))
    throw std::invalid_argument("to_bvh_text: the frame time must be a finite number of seconds > 0");
  for (float v : m.values)
    if (!std::isfinite(v)) throw std::invalid_argument("to_bvh_text: a non-finite channel value");
  return children;
}

}  // namespace

std::string to_bvh_text(const BvhMotion& m) {
  const std::vector<std::vector<std::size_t>> children = writable_children(m);
  std::string out = "HIERARCHY\n";
  auto tabs = [&](std::size_t n) { out.append(n, '\t'); };
  auto vec = [&](const glm::vec3& v) {
    for (int a = 0; a < 3; ++a) {
      out += ' ';
      append_float(out, v[a]);
    }
    out += '\n';
  };
  // Depth-first with an explicit stack: (joint, depth, next child to visit).
  struct Visit {
    std::size_t joint, depth, next = 0;
  };
  std::vector<Visit> stack{{0, 0}};
  std::size_t opened = 0;
  auto open = [&](const Visit& v) {
    const BvhJoint& j = m.joints[v.joint];
    // The file lists joints depth first; any other order would read back reordered.
    if (v.joint != opened++)
      throw std::invalid_argument("to_bvh_text: joint '" + j.name + "' is out of depth-first order");
    tabs(v.depth);
    out += (v.joint == 0 ? "ROOT " : "JOINT ") + j.name + "\n";
    tabs(v.depth);
    out += "{\n";
    tabs(v.depth + 1);
    out += "OFFSET";
    vec(j.offset);
    tabs(v.depth + 1);
    out += "CHANNELS " + std::to_string(j.channels.size());
    for (BvhChannel c : j.channels) out += std::string(" ") + bvh_channel_name(c);
    out += '\n';
  };
  open(stack.back());
  while (!stack.empty()) {
    Visit& v = stack.back();
    const auto& kids = children[v.joint];
    if (v.next < kids.size()) {
      const Visit child{kids[v.next++], v.depth + 1};
      open(child);
      stack.push_back(child);
      continue;
    }
    const BvhJoint& j = m.joints[v.joint];
    if (j.has_end_site) {
      tabs(v.depth + 1);
      out += "End Site\n";
      tabs(v.depth + 1);
      out += "{\n";
      tabs(v.depth + 2);
      out += "OFFSET";
      vec(j.end_site);
      tabs(v.depth + 1);
      out += "}\n";
    }
    tabs(v.depth);
    out += "}\n";
    stack.pop_back();
  }
  out += "MOTION\nFrames: " + std::to_string(m.frames) + "\nFrame Time: ";
  append_double(out, m.frame_time);
  out += '\n';
  for (std::size_t f = 0; f < m.frames; ++f) {
    for (std::size_t c = 0; c < m.channels; ++c) {
      if (c) out += ' ';
      append_float(out, m.values[f * m.channels + c]);
    }
    out += '\n';
  }
  return out;
}

void write_bvh(const BvhMotion& motion, const std::filesystem::path& path) {
  write_file_atomically(path, to_bvh_text(motion));
}

}  // namespace simhuman::io
