// The skeleton transform system (see skeleton.hpp). The arithmetic lives in
// skeleton_kernels.cpp (baseline and AVX2 + FMA builds, picked at run time); this
// file validates, gathers angles from the ECS and writes the results back.
#include "systems/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "ecs/error.hpp"
#include "systems/skeleton_kernels.hpp"

namespace simhuman::systems {

namespace {

const kernels::SkeletonKernels& best_kernels() {
  static const kernels::SkeletonKernels k = [] {
#if defined(__x86_64__)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return kernels::skeleton_avx2_kernels();
#endif
    return kernels::skeleton_baseline_kernels();
  }();
  return k;
}

static_assert(sizeof(glm::vec3) == 3 * sizeof(float) && sizeof(glm::mat4) == 16 * sizeof(float));
static_assert(sizeof(JointTransform) == sizeof(glm::mat4), "JointTransform arrays are matrix arrays");

}  // namespace

void fast_sincos(float x, float& s, float& c) { best_kernels().sincos(&x, &s, &c, 1); }

void fast_sincos(const float* x, float* s, float* c, std::size_t n) { best_kernels().sincos(x, s, c, n); }

glm::mat4 root_matrix(const RootTransform& root) {
  const float s = std::sin(root.heading), c = std::cos(root.heading);
  glm::mat4 m(1.0f);
  m[0] = glm::vec4(c, 0, -s, 0);
  m[2] = glm::vec4(s, 0, c, 0);
  m[3] = glm::vec4(root.translation, 1.0f);
  return m;
}

glm::mat4 joint_local_matrix(glm::vec3 centre, glm::vec3 a) {
  glm::mat4 m = glm::translate(glm::mat4(1.0f), centre);
  m = glm::rotate(m, a.x, glm::vec3(1, 0, 0));
  m = glm::rotate(m, a.y, glm::vec3(0, 1, 0));
  m = glm::rotate(m, a.z, glm::vec3(0, 0, 1));
  return glm::translate(m, -centre);
}

std::shared_ptr<const SkeletonLayout> make_skeleton_layout(const BodyModel& model) {
  const std::size_t n = model.joints.size();
  if (n > 32767) throw std::invalid_argument("make_skeleton_layout: more than 32767 joints");
  auto l = std::make_shared<SkeletonLayout>();
  l->parents.resize(n);
  l->subtree_end.resize(n);
  l->centres.resize(n);
  l->min.resize(n);
  l->max.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const JointDef& d = model.joints[i];
    if (d.parent >= static_cast<int>(i) || d.parent < -1)
      throw std::invalid_argument("make_skeleton_layout: joint '" + d.name + "' does not follow its parent");
    l->parents[i] = static_cast<std::int16_t>(d.parent);
    l->centres[i] = d.centre;
    l->min[i] = d.min;
    l->max[i] = d.max;
  }
  // Subtree ends: one past the last descendant (children follow their parents, so
  // a reverse sweep sees every child before its parent).
  for (std::size_t i = 0; i < n; ++i) l->subtree_end[i] = static_cast<std::uint16_t>(i + 1);
  for (std::size_t i = n; i-- > 0;)
    if (l->parents[i] >= 0) l->subtree_end[l->parents[i]] = std::max(l->subtree_end[l->parents[i]], l->subtree_end[i]);
  std::vector<int> depth(n, 0);
  for (std::size_t i = 0; i < n; ++i) depth[i] = l->parents[i] < 0 ? 0 : depth[l->parents[i]] + 1;
  l->level_order.resize(n);
  std::iota(l->level_order.begin(), l->level_order.end(), std::uint16_t{0});
  std::stable_sort(l->level_order.begin(), l->level_order.end(),
                   [&](std::uint16_t a, std::uint16_t b) { return depth[a] < depth[b]; });
  return l;
}

void SkeletonJob::validate() const {
  const std::size_t n = parents.size();
  if (centres.size() != n || angles.size() != n || world.size() != n)
    throw std::invalid_argument("SkeletonJob: parents, centres, angles and world must have one entry per joint");
  if (!(min.empty() && max.empty()) && (min.size() != n || max.size() != n))
    throw std::invalid_argument("SkeletonJob: min and max must be empty or have one entry per joint");
  for (std::size_t i = 0; i < n; ++i)
    if (parents[i] >= static_cast<int>(i) || parents[i] < -1)
      throw std::invalid_argument("SkeletonJob: joint " + std::to_string(i) + " does not follow its parent");
}

namespace {

// The per-joint arrays run_flat reads: the limits are both given or both null (no clamping).
struct FlatJoints {
  const std::int16_t* parents;
  const glm::vec3* centres;
  const glm::vec3* angles;
  const glm::vec3* lo = nullptr;
  const glm::vec3* hi = nullptr;
};

void run_flat(const FlatJoints& joints, const glm::mat4& root, glm::mat4* world, std::size_t from, std::size_t to) {
  const std::int16_t* parents = joints.parents;
  const glm::vec3 *centres = joints.centres, *angles = joints.angles, *lo = joints.lo, *hi = joints.hi;
  const float* a = &angles[0].x;
  thread_local std::vector<float> clamped;
  if (lo) {
    clamped.resize(3 * to);
    for (std::size_t i = from; i < to; ++i) {
      const glm::vec3 v = glm::clamp(angles[i], lo[i], hi[i]);
      clamped[3 * i] = v.x, clamped[3 * i + 1] = v.y, clamped[3 * i + 2] = v.z;
    }
    a = clamped.data();
  }
  best_kernels().local_to_world(parents, &centres[0].x, a, &root[0][0], &world[0][0][0], from, to, nullptr);
}

struct LayoutCache {
  std::vector<std::pair<std::weak_ptr<const BodyAsset>, std::shared_ptr<const SkeletonLayout>>> entries;
};

std::shared_ptr<const SkeletonLayout> layout_for(ecs::World& w, const std::shared_ptr<const BodyAsset>& body) {
  LayoutCache* cache = w.try_resource<LayoutCache>();
  if (!cache) cache = &w.emplace_resource<LayoutCache>();
  auto& e = cache->entries;
  e.erase(std::remove_if(e.begin(), e.end(), [](const auto& x) { return x.first.expired(); }), e.end());
  for (const auto& [asset, layout] : e)
    if (asset.lock() == body) return layout;
  auto layout = make_skeleton_layout(body->model);
  e.emplace_back(body, layout);
  return layout;
}

template <typename T>
T& checked(T* p, const char* what) {
  if (!p) throw ecs::Error(std::string("skeleton: a joint entity of a person has no ") + what);
  return *p;
}

// One person's joints [from, to): angles from the Joint components (clamped to
// each joint's own limits), matrices straight into the JointTransforms.
void update_person(const Person& p, const RootTransform& r, Skeleton& sk, std::size_t from, std::size_t to,
                   const ecs::Storage<Joint>& js, ecs::Storage<JointTransform>& ts) {
  const SkeletonLayout& l = *sk.layout;
  const std::size_t n = l.size();
  if (p.joints.size() != n) throw ecs::Error("skeleton: a person's joint list does not match its layout");
  to = std::min(to, n);
  if (from >= to) return;
  thread_local std::vector<float> angles;
  angles.resize(3 * to);
  float* a = angles.data();
  auto gather = [&](const Joint& jt, std::size_t i) {
    a[3 * i] = std::min(std::max(jt.angles.x, jt.min.x), jt.max.x);
    a[3 * i + 1] = std::min(std::max(jt.angles.y, jt.min.y), jt.max.y);
    a[3 * i + 2] = std::min(std::max(jt.angles.z, jt.min.z), jt.max.z);
  };
  if (sk.joint_version != js.version() || sk.transform_version != ts.version()) {
    // Re-derive the cache: are both component sets contiguous and in joint order?
    const std::uint32_t jb = js.index_of(p.joints[0]), tb = ts.index_of(p.joints[0]);
    bool contiguous = jb != ecs::SparseSet::npos && tb != ecs::SparseSet::npos;
    for (std::size_t i = 1; contiguous && i < n; ++i)
      contiguous = js.index_of(p.joints[i]) == jb + i && ts.index_of(p.joints[i]) == tb + i;
    sk.contiguous = contiguous;
    sk.joint_base = jb;
    sk.transform_base = tb;
    sk.joint_version = js.version();
    sk.transform_version = ts.version();
  }
  const glm::mat4 root = root_matrix(r);
  const kernels::SkeletonKernels& k = best_kernels();
  if (sk.contiguous) {
    const Joint* j = js.values() + sk.joint_base;
    for (std::size_t i = from; i < to; ++i) gather(j[i], i);
    JointTransform* o = ts.values() + sk.transform_base;
    const bool full = from == 0 && to == n && l.level_order.size() == n;
    k.local_to_world(l.parents.data(), &l.centres[0].x, a, &root[0][0], &o[0].world[0][0], from, to,
                     full ? l.level_order.data() : nullptr);
  } else {
    for (std::size_t i = from; i < to; ++i) gather(checked(js.try_get(p.joints[i]), "Joint"), i);
    thread_local std::vector<glm::mat4> world;
    thread_local std::vector<JointTransform*> out;
    world.resize(to);
    out.resize(to);
    // Parents of [from, to) outside it are read too: take everything below `to`.
    for (std::size_t i = 0; i < to; ++i) {
      out[i] = &checked(ts.try_get(p.joints[i]), "JointTransform");
      world[i] = out[i]->world;
    }
    k.local_to_world(l.parents.data(), &l.centres[0].x, a, &root[0][0], &world[0][0][0], from, to, nullptr);
    for (std::size_t i = from; i < to; ++i) out[i]->world = world[i];
  }
  ++sk.updates;
}

}  // namespace

void SkeletonJob::run() const {
  validate();
  const std::size_t end = std::min(to, parents.size());
  if (from >= end) return;
  run_flat({parents.data(), centres.data(), angles.data(), min.empty() ? nullptr : min.data(),
            max.empty() ? nullptr : max.data()},
           root, world.data(), from, end);
}

void compute_pose(const SkeletonLayout& l, SkeletonPose& pose, const glm::mat4& root, std::size_t from,
                  std::size_t to) {
  const std::size_t n = l.size();
  if (pose.angles.size() != n || pose.world.size() != n)
    throw std::invalid_argument("compute_pose: angles/world do not match the layout");
  to = std::min(to, n);
  if (from >= to) return;
  for (std::size_t i = from; i < to; ++i) pose.angles[i] = glm::clamp(pose.angles[i], l.min[i], l.max[i]);
  run_flat({l.parents.data(), l.centres.data(), pose.angles.data()}, root, pose.world.data(), from, to);
}

void attach_skeleton(ecs::World& w, ecs::Entity person) {
  const Person* p = w.try_get<Person>(person);
  if (!p) throw ecs::Error("attach_skeleton: " + w.describe(person) + " is not a person");
  if (!w.has<Skeleton>(person)) {
    w.add<Skeleton>(person, Skeleton{layout_for(w, p->body), 0});
    p = &w.get<Person>(person);
  }
  for (ecs::Entity j : p->joints)
    if (!w.has<JointTransform>(j)) w.add<JointTransform>(j);
  update_skeleton(w, person);
}

void attach_skeletons(ecs::World& w) {
  std::vector<ecs::Entity> todo;
  w.each<const Person>(ecs::exclude<Skeleton>, [&](ecs::Entity e, const Person&) { todo.push_back(e); });
  for (ecs::Entity e : todo) attach_skeleton(w, e);
}

void update_person_skeleton(const Person& p, const RootTransform& r, Skeleton& s, const ecs::Storage<Joint>& joints,
                            ecs::Storage<JointTransform>& transforms) {
  update_person(p, r, s, 0, SIZE_MAX, joints, transforms);
}

void update_skeletons_system(ecs::Query<const Person, const RootTransform, Skeleton> persons,
                             ecs::Query<const Joint, JointTransform> joints) {
  // The storages exist when any person has a Skeleton (attach_skeleton creates
  // them) and do not change mid-stage; the kernel walks them directly.
  const ecs::Storage<Joint>* js = joints.storage<const Joint>();
  ecs::Storage<JointTransform>* ts = joints.storage<JointTransform>();
  if (!js || !ts) return;
  persons.par_each([&](const Person& p, const RootTransform& r,
                       Skeleton& s) { update_person(p, r, s, 0, SIZE_MAX, *js, *ts); },
                   16);
}

void update_skeletons(ecs::World& w) {
  update_skeletons_system(ecs::Query<const Person, const RootTransform, Skeleton>(w, nullptr),
                          ecs::Query<const Joint, JointTransform>(w, nullptr));
}

void gather_joints(const Person& person, const ecs::Query<Joint>& joints, std::vector<glm::vec3>& angles,
                   std::vector<std::uint8_t>& fixed) {
  const std::size_t n = person.joints.size();
  angles.resize(n);
  fixed.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Joint& j = joints.get<Joint>(person.joints[i]);
    angles[i] = j.angles;
    fixed[i] = j.fixed ? 1 : 0;
  }
}

void update_skeleton(ecs::World& w, ecs::Entity person, std::size_t from, std::size_t to) {
  Skeleton* s = w.try_get<Skeleton>(person);
  if (!s) throw ecs::Error("update_skeleton: " + w.describe(person) + " has no Skeleton (call attach_skeleton)");
  const RootTransform* r = w.try_get<RootTransform>(person);
  update_person(w.get<Person>(person), r ? *r : RootTransform{}, *s, from, to, w.storage<Joint>(),
                w.storage<JointTransform>());
}

}  // namespace simhuman::systems
