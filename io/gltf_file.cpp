// glTF 2.0 export (io/gltf_file.hpp): a tinygltf::Model assembled in one buffer,
// written as GLB.
#include "io/gltf_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include <tiny_gltf.h>
#include <glm/gtc/quaternion.hpp>

#include "io/text_scanner.hpp"

namespace simhuman::io {

namespace {

// Rx(a.x)·Ry(a.y)·Rz(a.z) as a unit quaternion (components/joint.hpp's convention).
glm::dquat joint_quat(glm::vec3 a) {
  return glm::angleAxis(double(a.x), glm::dvec3(1, 0, 0)) * glm::angleAxis(double(a.y), glm::dvec3(0, 1, 0)) *
         glm::angleAxis(double(a.z), glm::dvec3(0, 0, 1));
}

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Appends typed arrays to the one buffer, each with its view and accessor.
class Builder {
 public:
  explicit Builder(tinygltf::Model& m) : m_(m) { m_.buffers.emplace_back(); }

  // An accessor over `count` elements of `type` (TINYGLTF_TYPE_*) made of
  // `components` values of componentType; `target` the view's (0: none).
  int add(const void* data, std::size_t bytes, int component_type, int type, std::size_t count, int target,
          std::vector<double> min = {}, std::vector<double> max = {}) {
    std::vector<unsigned char>& buf = m_.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = bytes;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    m_.bufferViews.push_back(view);
    tinygltf::Accessor acc;
    acc.bufferView = static_cast<int>(m_.bufferViews.size() - 1);
    acc.byteOffset = 0;
    acc.componentType = component_type;
    acc.type = type;
    acc.count = count;
    acc.minValues = std::move(min);
    acc.maxValues = std::move(max);
    m_.accessors.push_back(acc);
    return static_cast<int>(m_.accessors.size() - 1);
  }

  int floats(const std::vector<float>& v, int type, int width, int target = 0, bool bounds = false) {
    std::vector<double> lo, hi;
    if (bounds && !v.empty()) {
      lo.assign(static_cast<std::size_t>(width), std::numeric_limits<double>::infinity());
      hi.assign(static_cast<std::size_t>(width), -std::numeric_limits<double>::infinity());
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::size_t c = i % static_cast<std::size_t>(width);
        lo[c] = std::min(lo[c], double(v[i]));
        hi[c] = std::max(hi[c], double(v[i]));
      }
    }
    return add(v.data(), v.size() * sizeof(float), TINYGLTF_COMPONENT_TYPE_FLOAT, type,
               v.size() / static_cast<std::size_t>(width), target, std::move(lo), std::move(hi));
  }

 private:
  tinygltf::Model& m_;
};

// Checks the export and says what is wrong.
void check(const GltfExport& e) {
  const std::size_t frames = e.times.size();
  if (frames == 0) throw std::invalid_argument("to_glb: expected at least one frame time");
  for (std::size_t i = 0; i < frames; ++i)
    if (!std::isfinite(e.times[i]) || (i > 0 && !(e.times[i] > e.times[i - 1])))
      throw std::invalid_argument("to_glb: the frame times must be finite and increasing");
  for (std::size_t b = 0; b < e.bodies.size(); ++b) {
    const GltfBody& body = e.bodies[b];
    if (!body.model || !body.skin)
      throw std::invalid_argument("to_glb: body " + std::to_string(b) + " has no model or skin");
    if (body.skin->joint_count != body.model->joints.size() || body.model->joints.empty())
      throw std::invalid_argument("to_glb: body '" + body.model->name + "' has a skin of another joint count");
  }
  for (const GltfPerson& p : e.people) {
    if (p.body >= e.bodies.size()) throw std::invalid_argument("to_glb: person '" + p.name + "' has an unknown body");
    const std::size_t nj = e.bodies[p.body].model->joints.size();
    if (p.angles.size() != frames || p.root.size() != frames)
      throw std::invalid_argument("to_glb: person '" + p.name + "' has " + std::to_string(p.angles.size()) +
                                  " frames of angles and " + std::to_string(p.root.size()) + " of roots, expected " +
                                  std::to_string(frames));
    for (std::size_t f = 0; f < frames; ++f) {
      if (p.angles[f].size() != nj)
        throw std::invalid_argument("to_glb: person '" + p.name + "' frame " + std::to_string(f) + " has " +
                                    std::to_string(p.angles[f].size()) + " joints, expected " + std::to_string(nj));
      for (const glm::vec3& a : p.angles[f])
        if (!finite(a)) throw std::invalid_argument("to_glb: person '" + p.name + "' has a non-finite angle");
      if (!finite(p.root[f].translation) || !std::isfinite(p.root[f].heading))
        throw std::invalid_argument("to_glb: person '" + p.name + "' has a non-finite root");
    }
  }
  for (const GltfBall& b : e.balls) {
    if (b.position.size() != frames)
      throw std::invalid_argument("to_glb: ball '" + b.name + "' has " + std::to_string(b.position.size()) +
                                  " positions, expected " + std::to_string(frames));
    if (!(b.radius > 0) || !std::isfinite(b.radius))
      throw std::invalid_argument("to_glb: ball '" + b.name + "' has no radius");
    for (const glm::vec3& v : b.position)
      if (!finite(v)) throw std::invalid_argument("to_glb: ball '" + b.name + "' has a non-finite position");
  }
}

// A body's vertex accessors and its triangles grouped by face colour.
struct BodyData {
  int position = -1, normal = -1, joints = -1, weights = -1;
  std::vector<std::pair<glm::vec3, int>> groups;  // face colour, index accessor
};

BodyData add_body(Builder& b, const GltfBody& body) {
  const SkinAsset& s = *body.skin;
  const std::size_t n = s.vertex_count;
  std::vector<float> pos(n * 3), nor(n * 3), wts(n * 4);
  std::vector<std::uint16_t> jts(n * 4);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t a = 0; a < 3; ++a) {
      pos[i * 3 + a] = s.rest[a * n + i];
      nor[i * 3 + a] = s.rest[(3 + a) * n + i];
    }
    glm::vec3 nv(nor[i * 3], nor[i * 3 + 1], nor[i * 3 + 2]);
    const float len = glm::length(nv);
    nv = len > 0 ? nv / len : glm::vec3(0, 1, 0);  // glTF wants unit normals
    for (std::size_t a = 0; a < 3; ++a) nor[i * 3 + a] = nv[static_cast<int>(a)];
    for (std::size_t k = 0; k < 4; ++k) {
      jts[i * 4 + k] = s.vertex_joints[i][k];
      wts[i * 4 + k] = s.vertex_weights[i][k];
    }
  }
  BodyData d;
  d.position = b.floats(pos, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  d.normal = b.floats(nor, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER);
  d.joints = b.add(jts.data(), jts.size() * 2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, n,
                   TINYGLTF_TARGET_ARRAY_BUFFER);
  d.weights = b.floats(wts, TINYGLTF_TYPE_VEC4, 4, TINYGLTF_TARGET_ARRAY_BUFFER);
  // Triangles by face colour, in first-seen order.
  std::vector<std::pair<glm::vec3, std::vector<std::uint32_t>>> by_colour;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    const glm::vec3 c = t < s.face_colors.size() ? s.face_colors[t] : glm::vec3(0.8f);
    auto it = std::find_if(by_colour.begin(), by_colour.end(), [&](const auto& g) { return g.first == c; });
    if (it == by_colour.end()) it = by_colour.insert(by_colour.end(), {c, {}});
    it->second.insert(it->second.end(), s.triangles[t].begin(), s.triangles[t].end());
  }
  for (const auto& [colour, idx] : by_colour)
    d.groups.emplace_back(colour, b.add(idx.data(), idx.size() * 4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                        TINYGLTF_TYPE_SCALAR, idx.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER));
  return d;
}

int add_material(tinygltf::Model& m, glm::vec3 colour, const std::string& name) {
  tinygltf::Material mat;
  mat.name = name;
  const glm::vec3 c = glm::clamp(colour, glm::vec3(0.0f), glm::vec3(1.0f));
  mat.pbrMetallicRoughness.baseColorFactor = {c.x, c.y, c.z, 1.0};
  mat.pbrMetallicRoughness.metallicFactor = 0.0;
  mat.pbrMetallicRoughness.roughnessFactor = 0.8;
  m.materials.push_back(mat);
  return static_cast<int>(m.materials.size() - 1);
}

// A UV sphere of unit radius (scaled by its node), positions and normals alike.
int add_sphere(tinygltf::Model& m, Builder& b, int material) {
  constexpr int rings = 12, segments = 24;
  std::vector<float> pos;
  std::vector<std::uint16_t> idx;
  for (int r = 0; r <= rings; ++r) {
    const double th = std::numbers::pi * r / rings;
    for (int s = 0; s <= segments; ++s) {
      const double ph = 2 * std::numbers::pi * s / segments;
      pos.push_back(static_cast<float>(std::sin(th) * std::cos(ph)));
      pos.push_back(static_cast<float>(std::cos(th)));
      pos.push_back(static_cast<float>(std::sin(th) * std::sin(ph)));
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const auto a = static_cast<std::uint16_t>(r * (segments + 1) + s),
                 c = static_cast<std::uint16_t>(a + segments + 1);
      if (r > 0) idx.insert(idx.end(), {a, static_cast<std::uint16_t>(a + 1), c});
      if (r + 1 < rings)
        idx.insert(idx.end(), {static_cast<std::uint16_t>(a + 1), static_cast<std::uint16_t>(c + 1), c});
    }
  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = b.floats(pos, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  prim.attributes["NORMAL"] = b.floats(pos, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER);
  prim.indices = b.add(idx.data(), idx.size() * 2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR,
                       idx.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  prim.material = material;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = "ball";
  mesh.primitives.push_back(prim);
  m.meshes.push_back(mesh);
  return static_cast<int>(m.meshes.size() - 1);
}

std::vector<double> quat_of(const glm::dquat& q) { return {q.x, q.y, q.z, q.w}; }

// Frame-by-frame rotations as an output accessor, each kept on the side of the last.
int rotations(Builder& b, const std::vector<glm::dquat>& qs) {
  std::vector<float> out;
  out.reserve(qs.size() * 4);
  glm::dquat prev(1, 0, 0, 0);
  for (glm::dquat q : qs) {
    q = glm::normalize(q);
    if (glm::dot(q, prev) < 0) q = -q;
    prev = q;
    out.insert(out.end(),
               {static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z), static_cast<float>(q.w)});
  }
  return b.floats(out, TINYGLTF_TYPE_VEC4, 4);
}

int translations(Builder& b, const std::vector<glm::vec3>& vs) {
  std::vector<float> out;
  out.reserve(vs.size() * 3);
  for (const glm::vec3& v : vs) out.insert(out.end(), {v.x, v.y, v.z});
  return b.floats(out, TINYGLTF_TYPE_VEC3, 3);
}

void add_channel(tinygltf::Animation& anim, int input, int output, int node, const char* path) {
  tinygltf::AnimationSampler s;
  s.input = input;
  s.output = output;
  s.interpolation = "LINEAR";
  anim.samplers.push_back(s);
  tinygltf::AnimationChannel c;
  c.sampler = static_cast<int>(anim.samplers.size() - 1);
  c.target_node = node;
  c.target_path = path;
  anim.channels.push_back(c);
}

// One person: the root node, the joint nodes, the skin, the mesh node; its
// animation channels when there is more than one frame.
void add_person(tinygltf::Model& m, Builder& b, const GltfExport& e, const GltfPerson& p, int mesh,
                tinygltf::Animation& anim, int times, std::vector<int>& roots) {
  const BodyModel& model = *e.bodies[p.body].model;
  const std::size_t nj = model.joints.size(), nf = e.times.size();
  tinygltf::Node root;
  root.name = p.name;
  root.translation = {p.root[0].translation.x, p.root[0].translation.y, p.root[0].translation.z};
  root.rotation = quat_of(glm::angleAxis(double(p.root[0].heading), glm::dvec3(0, 1, 0)));
  const int root_index = static_cast<int>(m.nodes.size());
  m.nodes.push_back(root);
  const int first_joint = static_cast<int>(m.nodes.size());
  std::vector<float> ibm;
  for (std::size_t j = 0; j < nj; ++j) {
    const JointDef& jd = model.joints[j];
    tinygltf::Node n;
    n.name = p.name + "_" + jd.name;
    const glm::vec3 from = jd.parent < 0 ? glm::vec3(0.0f) : model.joints[static_cast<std::size_t>(jd.parent)].centre;
    const glm::vec3 t = jd.centre - from;
    n.translation = {t.x, t.y, t.z};
    n.rotation = quat_of(joint_quat(p.angles[0][j]));
    m.nodes.push_back(n);
    const int parent_node = jd.parent < 0 ? root_index : first_joint + jd.parent;
    m.nodes[static_cast<std::size_t>(parent_node)].children.push_back(first_joint + static_cast<int>(j));
    // T(−centre), column-major.
    ibm.insert(ibm.end(), {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -jd.centre.x, -jd.centre.y, -jd.centre.z, 1});
  }
  tinygltf::Skin skin;
  skin.name = p.name;
  skin.inverseBindMatrices = b.floats(ibm, TINYGLTF_TYPE_MAT4, 16);
  skin.skeleton = root_index;
  for (std::size_t j = 0; j < nj; ++j) skin.joints.push_back(first_joint + static_cast<int>(j));
  m.skins.push_back(skin);
  tinygltf::Node body_node;
  body_node.name = p.name + "_body";
  body_node.mesh = mesh;
  body_node.skin = static_cast<int>(m.skins.size() - 1);
  roots.push_back(root_index);
  roots.push_back(static_cast<int>(m.nodes.size()));
  m.nodes.push_back(body_node);
  if (nf < 2) return;
  std::vector<glm::vec3> where(nf);
  std::vector<glm::dquat> turn(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    where[f] = p.root[f].translation;
    turn[f] = glm::angleAxis(double(p.root[f].heading), glm::dvec3(0, 1, 0));
  }
  add_channel(anim, times, translations(b, where), root_index, "translation");
  add_channel(anim, times, rotations(b, turn), root_index, "rotation");
  for (std::size_t j = 0; j < nj; ++j) {
    std::vector<glm::dquat> qs(nf);
    for (std::size_t f = 0; f < nf; ++f) qs[f] = joint_quat(p.angles[f][j]);
    add_channel(anim, times, rotations(b, qs), first_joint + static_cast<int>(j), "rotation");
  }
}

}  // namespace

std::vector<std::uint8_t> to_glb(const GltfExport& e) {
  check(e);
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = e.generator;
  Builder b(m);
  const std::size_t nf = e.times.size();
  const int times = nf > 1 ? b.floats(e.times, TINYGLTF_TYPE_SCALAR, 1, 0, true) : -1;
  tinygltf::Animation anim;
  anim.name = "run";

  std::vector<BodyData> data;
  for (const GltfBody& body : e.bodies) data.push_back(add_body(b, body));
  // One mesh per (body, tint): the accessors shared, the materials the tint's.
  std::map<std::pair<std::size_t, std::array<float, 3>>, int> meshes;
  std::vector<int> roots;
  for (const GltfPerson& p : e.people) {
    const std::array<float, 3> key{p.tint.x, p.tint.y, p.tint.z};
    auto it = meshes.find({p.body, key});
    if (it == meshes.end()) {
      const BodyData& d = data[p.body];
      tinygltf::Mesh mesh;
      mesh.name = e.bodies[p.body].model->name;
      for (std::size_t g = 0; g < d.groups.size(); ++g) {
        tinygltf::Primitive prim;
        prim.attributes = {{"POSITION", d.position},
                           {"NORMAL", d.normal},
                           {"JOINTS_0", d.joints},
                           {"WEIGHTS_0", d.weights}};
        prim.indices = d.groups[g].second;
        prim.material = add_material(m, d.groups[g].first * p.tint, mesh.name + "_" + std::to_string(g));
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        mesh.primitives.push_back(prim);
      }
      m.meshes.push_back(mesh);
      it = meshes.emplace(std::pair{p.body, key}, static_cast<int>(m.meshes.size() - 1)).first;
    }
    add_person(m, b, e, p, it->second, anim, times, roots);
  }
  if (!e.balls.empty()) {
    for (const GltfBall& ball : e.balls) {
      const int mesh = add_sphere(m, b, add_material(m, ball.colour, ball.name));
      tinygltf::Node n;
      n.name = ball.name;
      n.mesh = mesh;
      n.translation = {ball.position[0].x, ball.position[0].y, ball.position[0].z};
      n.scale = {ball.radius, ball.radius, ball.radius};
      roots.push_back(static_cast<int>(m.nodes.size()));
      m.nodes.push_back(n);
      if (nf > 1) add_channel(anim, times, translations(b, ball.position), roots.back(), "translation");
    }
  }
  if (!anim.channels.empty()) m.animations.push_back(anim);
  tinygltf::Scene scene;
  scene.name = "simhuman";
  scene.nodes = roots;
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  m.buffers[0].uri.clear();
  while (m.buffers[0].data.size() % 4) m.buffers[0].data.push_back(0);

  tinygltf::TinyGLTF writer;
  std::ostringstream os;
  if (!writer.WriteGltfSceneToStream(&m, os, false, true))
    throw std::runtime_error("to_glb: tinygltf could not write the model");
  const std::string s = os.str();
  return {s.begin(), s.end()};
}

void write_glb(const GltfExport& e, const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = to_glb(e);
  write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace simhuman::io
