#include "io/joint_file.hpp"

#include <map>
#include <stdexcept>

#include "io/vrml.hpp"

namespace simhuman::io {

namespace vrml_detail {
VrmlReadResult parse_vrml_impl(std::string_view text, std::string_view file_name, bool* explicit_name);
}

namespace {

constexpr std::size_t max_joint_depth = 256;

struct ParsedJoint {
  JointDef def;
  std::size_t name_offset = 0;
};

struct ParsedFile {
  std::string mesh;
  std::size_t mesh_offset = 0;
  std::vector<ParsedJoint> joints;
};

struct Open {
  std::size_t index;   // into joints
  std::size_t offset;  // of the NODE keyword
  std::size_t min_offset = 0, max_offset = 0;
  bool has_centre = false, has_min = false, has_max = false;
};

void add_warning(std::vector<std::string>* warnings, const TextScanner& sc, std::size_t offset, const std::string& m) {
  if (!warnings) return;
  SourcePos p = sc.pos_at(offset);
  warnings->push_back(sc.file_name() + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) +
                      ": warning: " + m);
}

glm::vec3 read_vec3(TextScanner& sc, const Token& keyword) {
  glm::vec3 v(0.0f);
  std::string kw(keyword.text);
  for (int i = 0; i < 3; ++i) {
    Token t = sc.next_in_line();
    if (t.empty()) sc.fail_expected(t, "a number after '" + kw + "' (x y z)", true);
    float f = 0;
    switch (parse_float(t.text, f)) {
      case NumberStatus::ok:
        break;
      case NumberStatus::not_finite:
        sc.fail(t.offset, "expected a finite number after '" + kw + "', found " + sc.describe(t) +
                              " (NaN and infinity are not allowed)");
      case NumberStatus::out_of_range:
        sc.fail(t.offset, "expected a number within float range after '" + kw + "', found " + sc.describe(t));
      default:
        if (is_non_finite_word(t.text))
          sc.fail(t.offset, "expected a finite number after '" + kw + "', found " + sc.describe(t) +
                                " (NaN and infinity are not allowed)");
        sc.fail_expected(t, "a number after '" + kw + "'");
    }
    v[i] = f;
  }
  if (!sc.at_line_end()) sc.fail_expected(sc.next_in_line(), "end of line after the 3 numbers of '" + kw + "'");
  return v;
}

ParsedFile parse_impl(TextScanner& sc, std::vector<std::string>* warnings) {
  ParsedFile out;
  Token t = sc.next();
  if (t.text != "MESH") sc.fail_expected(t, "'MESH' followed by the path of the VRML file");
  Token path = sc.rest_of_line();
  if (path.empty()) sc.fail_expected(path, "the path of the VRML file after MESH", true);
  out.mesh = std::string(path.text);
  out.mesh_offset = path.offset;

  std::vector<Open> stack;
  std::map<std::string, std::size_t, std::less<>> names;  // name -> NODE offset
  auto line_of = [&](std::size_t off) { return std::to_string(sc.pos_at(off).line); };
  auto name_of = [&](const Open& o) -> const std::string& { return out.joints[o.index].def.name; };

  for (;;) {
    t = sc.next();
    if (t.empty()) {
      if (!stack.empty())
        sc.fail_expected(t,
                         "END for NODE '" + name_of(stack.back()) + "' opened at line " + line_of(stack.back().offset));
      if (out.joints.empty()) sc.fail_expected(t, "at least one NODE");
      break;
    }
    if (t.text == "NODE") {
      Token name = sc.next_in_line();
      if (name.empty()) sc.fail_expected(name, "a joint name after NODE", true);
      auto prev = names.find(name.text);
      if (prev != names.end())
        sc.fail(name.offset, "expected a unique NODE name, found a second '" + std::string(name.text) +
                                 "' (first at line " + line_of(prev->second) + ")");
      if (stack.size() >= max_joint_depth)
        sc.fail(t.offset,
                "expected NODEs nested at most " + std::to_string(max_joint_depth) + " deep, found deeper nesting");
      if (!sc.at_line_end())
        sc.fail_expected(sc.next_in_line(), "end of line after 'NODE " + std::string(name.text) + "'");
      names.emplace(std::string(name.text), t.offset);
      ParsedJoint pj;
      pj.def.name = std::string(name.text);
      pj.def.parent = stack.empty() ? -1 : static_cast<int>(stack.back().index);
      pj.name_offset = name.offset;
      stack.push_back(Open{out.joints.size(), t.offset});
      out.joints.push_back(std::move(pj));
    } else if (t.text == "centre" || t.text == "center" || t.text == "min" || t.text == "max") {
      if (stack.empty()) sc.fail_expected(t, "NODE before '" + std::string(t.text) + "'");
      Open& o = stack.back();
      JointDef& jd = out.joints[o.index].def;
      bool& seen = t.text == "min" ? o.has_min : t.text == "max" ? o.has_max : o.has_centre;
      if (seen)
        sc.fail(t.offset,
                "expected one '" + std::string(t.text) + "' line in NODE '" + jd.name + "', found a second one");
      seen = true;
      glm::vec3 v = read_vec3(sc, t);
      if (t.text == "min") {
        jd.min = v;
        o.min_offset = t.offset;
      } else if (t.text == "max") {
        jd.max = v;
        o.max_offset = t.offset;
      } else {
        jd.centre = v;
      }
    } else if (t.text == "END") {
      if (stack.empty()) sc.fail_expected(t, "NODE or the end of the file (END without an open NODE)");
      const Open o = stack.back();
      const JointDef& jd = out.joints[o.index].def;
      Token name = sc.next_in_line();
      if (!name.empty() && name.text != jd.name) {
        for (std::size_t i = 0; i + 1 < stack.size(); ++i)
          if (name_of(stack[i]) == name.text)
            sc.fail(name.offset, "expected END " + jd.name + " to close NODE '" + jd.name + "' opened at line " +
                                     line_of(o.offset) + ", found END " + std::string(name.text) +
                                     " (is an END missing?)");
        add_warning(warnings, sc, name.offset,
                    "END name '" + std::string(name.text) + "' does not match NODE '" + jd.name + "' (opened at line " +
                        line_of(o.offset) + "); accepted as closing it");
      }
      if (!name.empty() && !sc.at_line_end())
        sc.fail_expected(sc.next_in_line(), "end of line after 'END " + std::string(name.text) + "'");
      for (int i = 0; i < 3; ++i) {
        if (jd.min[i] > jd.max[i]) {
          std::size_t at = o.has_max ? o.max_offset : o.has_min ? o.min_offset : o.offset;
          sc.fail(at, "expected min <= max about axis " + std::string(1, "xyz"[i]) + " in NODE '" + jd.name +
                          "', found min " + format_float(jd.min[i]) + " > max " + format_float(jd.max[i]));
        }
      }
      stack.pop_back();
    } else if (t.text == "MESH") {
      sc.fail(t.offset, "expected NODE, found a second MESH line (only one MESH line, at the start, is allowed)");
    } else {
      sc.fail_expected(t, stack.empty() ? "NODE" : "NODE, END, centre, min or max");
    }
  }
  return out;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

}  // namespace

std::vector<JointDef> parse_joint_file(std::string_view text, std::string_view file_name, std::string* mesh_file,
                                       std::vector<std::string>* warnings) {
  TextScanner sc(text, file_name);
  ParsedFile pf = parse_impl(sc, warnings);
  if (mesh_file) *mesh_file = pf.mesh;
  std::vector<JointDef> out;
  out.reserve(pf.joints.size());
  for (auto& j : pf.joints) out.push_back(std::move(j.def));
  return out;
}

BodyModel load_body(const std::filesystem::path& dat, std::vector<std::string>* warnings) {
  std::string text = read_text_file(dat);
  TextScanner sc(text, display_name(dat));
  ParsedFile pf = parse_impl(sc, warnings);
  std::filesystem::path wrl = dat.parent_path() / std::filesystem::path(pf.mesh);
  std::string wrl_text;
  try {
    wrl_text = read_text_file(wrl);
  } catch (const FileError& e) {
    sc.fail(pf.mesh_offset, "expected a readable VRML file after MESH, found '" + pf.mesh + "' (" + e.what() + ")");
  }
  bool explicit_name = false;
  VrmlReadResult vr = vrml_detail::parse_vrml_impl(wrl_text, display_name(wrl), &explicit_name);
  if (warnings) warnings->insert(warnings->end(), vr.warnings.begin(), vr.warnings.end());
  BodyModel model = std::move(vr.model);
  model.joints.clear();
  model.joints.reserve(pf.joints.size());
  for (auto& pj : pf.joints) {
    int m = model.find_mesh(pj.def.name);
    if (m < 0)
      sc.fail(pj.name_offset,
              "expected a mesh named '" + pj.def.name + "' in " + display_name(wrl) + " (the MESH file), found none");
    pj.def.mesh = m;
    model.joints.push_back(std::move(pj.def));
  }
  model.mesh_file = pf.mesh;
  if (!explicit_name) model.name = dat.stem().string();
  return model;
}

std::string to_joint_file(const BodyModel& model) {
  auto bad = [](const std::string& why) { throw std::invalid_argument("to_joint_file: " + why); };
  std::string mesh = model.mesh_file.empty() ? model.name + ".wrl" : model.mesh_file;
  if (mesh.empty() || is_space(mesh.front()) || is_space(mesh.back()) || mesh.find('\n') != std::string::npos ||
      mesh.find('\r') != std::string::npos || mesh.front() == '#')
    bad("the MESH path '" + mesh + "' cannot be written on one line");
  for (std::size_t i = 1; i < mesh.size(); ++i)
    if (mesh[i] == '#' && is_space(mesh[i - 1])) bad("the MESH path '" + mesh + "' contains ' #'");

  const std::size_t n = model.joints.size();
  std::map<std::string_view, std::size_t> seen;
  std::vector<std::vector<std::size_t>> children(n);
  std::vector<std::size_t> roots;
  for (std::size_t i = 0; i < n; ++i) {
    const JointDef& j = model.joints[i];
    if (j.name.empty() || j.name.front() == '#') bad("joint " + std::to_string(i) + " has an unwritable name");
    for (char c : j.name)
      if (is_space(c)) bad("joint name '" + j.name + "' contains whitespace");
    if (!seen.emplace(j.name, i).second) bad("joint name '" + j.name + "' is used twice");
    if (j.mesh < 0 || static_cast<std::size_t>(j.mesh) >= model.meshes.size() ||
        model.meshes[static_cast<std::size_t>(j.mesh)].name != j.name)
      bad("joint '" + j.name + "' does not move a mesh of the same name");
    if (j.parent == -1) {
      roots.push_back(i);
    } else if (j.parent < 0 || static_cast<std::size_t>(j.parent) >= n || static_cast<std::size_t>(j.parent) == i) {
      bad("joint '" + j.name + "' has an invalid parent index");
    } else {
      children[static_cast<std::size_t>(j.parent)].push_back(i);
    }
  }

  std::string out = "MESH " + mesh + "\n";
  std::size_t visited = 0;
  struct Frame {
    std::size_t joint, next_child;
  };
  auto line = [&](std::size_t depth, const char* kw, const glm::vec3& v) {
    out.append(2 * depth + 2, ' ');
    out += kw;
    for (int i = 0; i < 3; ++i) {
      out += ' ';
      append_float(out, v[i]);
    }
    out += '\n';
  };
  for (std::size_t r : roots) {
    std::vector<Frame> stack{{r, 0}};
    while (!stack.empty()) {
      Frame& f = stack.back();
      std::size_t depth = stack.size() - 1;
      const JointDef& j = model.joints[f.joint];
      if (f.next_child == 0) {
        if (stack.size() > max_joint_depth) bad("the joint tree is deeper than 256 levels");
        ++visited;
        out.append(2 * depth, ' ');
        out += "NODE " + j.name + "\n";
        line(depth, "centre", j.centre);
        line(depth, "min", j.min);
        line(depth, "max", j.max);
      }
      if (f.next_child < children[f.joint].size()) {
        std::size_t c = children[f.joint][f.next_child++];
        stack.push_back({c, 0});
        continue;
      }
      out.append(2 * depth, ' ');
      out += "END " + j.name + "\n";
      stack.pop_back();
    }
  }
  if (visited != n) bad("the parent links contain a cycle");
  return out;
}

void write_joint_file(const BodyModel& model, const std::filesystem::path& dat) {
  write_file_atomically(dat, to_joint_file(model));
}

void save_body(const BodyModel& model, const std::filesystem::path& dat) {
  BodyModel m = model;
  if (m.mesh_file.empty()) m.mesh_file = dat.stem().string() + ".wrl";
  std::string dat_text = to_joint_file(m);  // validate both before writing either
  std::string wrl_text = to_vrml(m);
  write_file_atomically(dat.parent_path() / std::filesystem::path(m.mesh_file), wrl_text);
  write_file_atomically(dat, dat_text);
}

}  // namespace simhuman::io
