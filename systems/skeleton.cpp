// The skeleton transform system (see skeleton.hpp).
//
// Speed notes: the job first computes sin/cos of all angles of a chunk of joints in
// one branch-free loop the compiler vectorises, then builds each joint's rotation
// Rx·Ry·Rz in closed form and multiplies it onto the parent's affine matrix with
// 4-wide column arithmetic (GCC/Clang vector extensions). The last row of every
// matrix stays exactly (0, 0, 0, 1).
#include "systems/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "ecs/error.hpp"

namespace simhuman::systems {

namespace {

typedef float v4 __attribute__((vector_size(16)));

inline v4 col(const glm::mat4& m, int k) {
  v4 r;
  std::memcpy(&r, &m[k], sizeof r);
  return r;
}
inline void set_col(glm::mat4& m, int k, v4 v) { std::memcpy(&m[k], &v, sizeof v); }

// Cody–Waite split of pi/2 and the minimax coefficients of sin and cos on [-pi/4, pi/4].
constexpr float kTwoOverPi = 0.636619772367581343f;
constexpr float kPio2a = 1.5703125f;
constexpr float kPio2b = 4.837512969970703125e-4f;
constexpr float kPio2c = 7.54978995489188216e-8f;
constexpr float kS1 = -1.6666654611e-1f, kS2 = 8.3321608736e-3f, kS3 = -1.9515295891e-4f;
constexpr float kC1 = 4.166664568298827e-2f, kC2 = -1.388731625493765e-3f, kC3 = 2.443315711809948e-5f;
constexpr float kRoundMagic = 12582912.0f;  // 1.5 * 2^23: adding and subtracting rounds to nearest

[[gnu::always_inline]] inline void sincos_kernel(float x, float& s, float& c) {
  float fq = x * kTwoOverPi;
  fq = (fq + kRoundMagic) - kRoundMagic;
  const int q = static_cast<int>(fq);
  const float r = ((x - fq * kPio2a) - fq * kPio2b) - fq * kPio2c;
  const float r2 = r * r;
  const float sr = r + r * r2 * (kS1 + r2 * (kS2 + r2 * kS3));
  const float cr = 1.0f - 0.5f * r2 + r2 * r2 * (kC1 + r2 * (kC2 + r2 * kC3));
  const bool swap = (q & 1) != 0;
  const float s0 = swap ? cr : sr;
  const float c0 = swap ? sr : cr;
  s = (q & 2) ? -s0 : s0;
  c = ((q + 1) & 2) ? -c0 : c0;
}

constexpr std::size_t kChunk = 64;  // joints per sincos batch (stack buffers)

}  // namespace

void fast_sincos(float x, float& s, float& c) { sincos_kernel(x, s, c); }

void fast_sincos(const float* x, float* s, float* c, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) sincos_kernel(x[i], s[i], c[i]);
}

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
    if (l->parents[i] >= 0)
      l->subtree_end[l->parents[i]] = std::max(l->subtree_end[l->parents[i]], l->subtree_end[i]);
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

// The hot loop, shared by SkeletonJob::run, compute_pose and the ECS path (which
// skip validation). fill(base, m, a) writes the 3m angles of joints [base, base+m);
// out(i) is joint i's matrix (written for i in [from, to), read for parents).
template <typename Fill, typename Out>
[[gnu::always_inline]] inline void run_kernel(const std::int16_t* parents, const glm::vec3* centres, const glm::mat4& root, std::size_t from,
                std::size_t to, Fill&& fill, Out&& out) {
  alignas(16) float a[kChunk * 3], s[kChunk * 3], c[kChunk * 3];
  const v4 r0 = col(root, 0), r1 = col(root, 1), r2 = col(root, 2), r3 = col(root, 3);
  for (std::size_t base = from; base < to; base += kChunk) {
    const std::size_t m = std::min(kChunk, to - base);
    fill(base, m, a);
    for (std::size_t k = 0; k < m * 3; ++k) sincos_kernel(a[k], s[k], c[k]);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = base + k;
      v4 p0, p1, p2, p3;
      const int par = parents[i];
      if (par < 0) {
        p0 = r0, p1 = r1, p2 = r2, p3 = r3;
      } else {
        const glm::mat4& P = out(static_cast<std::size_t>(par));
        p0 = col(P, 0), p1 = col(P, 1), p2 = col(P, 2), p3 = col(P, 3);
      }
      // W = P·Rx·Ry·Rz, one plane rotation of two columns at a time.
      const float sa = s[3 * k], ca = c[3 * k], sb = s[3 * k + 1], cb = c[3 * k + 1];
      const float sc = s[3 * k + 2], cc = c[3 * k + 2];
      const v4 x1 = p1 * ca + p2 * sa, x2 = p2 * ca - p1 * sa;  // ·Rx
      const v4 y0 = p0 * cb - x2 * sb, y2 = p0 * sb + x2 * cb;  // ·Ry
      const v4 w0 = y0 * cc + x1 * sc, w1 = x1 * cc - y0 * sc;  // ·Rz
      // Translation: P·(c − R·c) + p3 = p3 + (P − W)·c.
      const glm::vec3 ce = centres[i];
      const v4 w3 = p3 + (p0 - w0) * ce.x + (p1 - w1) * ce.y + (p2 - y2) * ce.z;
      glm::mat4& W = out(i);
      set_col(W, 0, w0);
      set_col(W, 1, w1);
      set_col(W, 2, y2);
      set_col(W, 3, w3);
    }
  }
}

// Copies angles [base, base+m) into a, clamped to [lo, hi] when given.
inline void fill_flat(const glm::vec3* angles, const glm::vec3* lo, const glm::vec3* hi, std::size_t base,
                      std::size_t m, float* a) {
  std::memcpy(a, &angles[base], m * sizeof(glm::vec3));
  if (lo) {
    const float* l = &lo[base].x;
    const float* h = &hi[base].x;
    for (std::size_t k = 0; k < m * 3; ++k) a[k] = std::min(std::max(a[k], l[k]), h[k]);
  }
}

void run_flat(const std::int16_t* parents, const glm::vec3* centres, const glm::vec3* angles, const glm::vec3* lo,
              const glm::vec3* hi, const glm::mat4& root, glm::mat4* world, std::size_t from, std::size_t to) {
  run_kernel(
      parents, centres, root, from, to,
      [&](std::size_t base, std::size_t m, float* a) { fill_flat(angles, lo, hi, base, m, a); },
      [world](std::size_t i) -> glm::mat4& { return world[i]; });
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
  auto clamped = [](const Joint& jt, float* a) {
    a[0] = std::min(std::max(jt.angles.x, jt.min.x), jt.max.x);
    a[1] = std::min(std::max(jt.angles.y, jt.min.y), jt.max.y);
    a[2] = std::min(std::max(jt.angles.z, jt.min.z), jt.max.z);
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
  if (sk.contiguous) {
    const Joint* j = js.values() + sk.joint_base;
    JointTransform* o = ts.values() + sk.transform_base;
    run_kernel(
        l.parents.data(), l.centres.data(), root, from, to,
        [j, &clamped](std::size_t base, std::size_t m, float* a) {
          for (std::size_t k = 0; k < m; ++k) clamped(j[base + k], a + 3 * k);
        },
        [o](std::size_t i) -> glm::mat4& { return o[i].world; });
  } else {
    thread_local std::vector<JointTransform*> out;
    thread_local std::vector<const Joint*> in;
    if (out.size() < n) {
      out.resize(n);
      in.resize(n);
    }
    // Parents of [from, to) outside it are read too: look up everything below `to`.
    for (std::size_t i = 0; i < to; ++i) out[i] = &checked(ts.try_get(p.joints[i]), "JointTransform");
    for (std::size_t i = from; i < to; ++i) in[i] = &checked(js.try_get(p.joints[i]), "Joint");
    JointTransform* const* o = out.data();
    const Joint* const* j = in.data();
    run_kernel(
        l.parents.data(), l.centres.data(), root, from, to,
        [j, &clamped](std::size_t base, std::size_t m, float* a) {
          for (std::size_t k = 0; k < m; ++k) clamped(*j[base + k], a + 3 * k);
        },
        [o](std::size_t i) -> glm::mat4& { return o[i]->world; });
  }
  ++sk.updates;
}

}  // namespace

void SkeletonJob::run() const {
  validate();
  const std::size_t end = std::min(to, parents.size());
  if (from >= end) return;
  run_flat(parents.data(), centres.data(), angles.data(), min.empty() ? nullptr : min.data(),
           max.empty() ? nullptr : max.data(), root, world.data(), from, end);
}

void compute_pose(const SkeletonLayout& l, SkeletonPose& pose, const glm::mat4& root, std::size_t from,
                  std::size_t to) {
  const std::size_t n = l.size();
  if (pose.angles.size() != n || pose.world.size() != n)
    throw std::invalid_argument("compute_pose: angles/world do not match the layout");
  to = std::min(to, n);
  if (from >= to) return;
  for (std::size_t i = from; i < to; ++i) pose.angles[i] = glm::clamp(pose.angles[i], l.min[i], l.max[i]);
  run_flat(l.parents.data(), l.centres.data(), pose.angles.data(), nullptr, nullptr, root, pose.world.data(), from,
           to);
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

void update_skeletons_system(ecs::Query<const Person, const RootTransform, Skeleton> persons,
                             ecs::Query<const Joint, JointTransform> joints) {
  // The query declares write access to JointTransform; the storages exist when any
  // person has a Skeleton (attach_skeleton creates them) and do not change mid-stage.
  ecs::World& w = const_cast<ecs::World&>(joints.world());
  const ecs::Storage<Joint>* js = w.find_storage<Joint>();
  ecs::Storage<JointTransform>* ts = w.find_storage<JointTransform>();
  if (!js || !ts) return;
  persons.par_each([&](const Person& p, const RootTransform& r, Skeleton& s) { update_person(p, r, s, 0, SIZE_MAX, *js, *ts); },
                   16);
}

void update_skeletons(ecs::World& w) {
  update_skeletons_system(ecs::Query<const Person, const RootTransform, Skeleton>(w, nullptr),
                          ecs::Query<const Joint, JointTransform>(w, nullptr));
}

void update_skeleton(ecs::World& w, ecs::Entity person, std::size_t from, std::size_t to) {
  Skeleton* s = w.try_get<Skeleton>(person);
  if (!s) throw ecs::Error("update_skeleton: " + w.describe(person) + " has no Skeleton (call attach_skeleton)");
  const RootTransform* r = w.try_get<RootTransform>(person);
  update_person(w.get<Person>(person), r ? *r : RootTransform{}, *s, from, to, w.storage<Joint>(),
                w.storage<JointTransform>());
}

}  // namespace simhuman::systems
