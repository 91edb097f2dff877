// Reach inverse kinematics (see reach.hpp): the chain builder, the three solvers
// over one shared evaluation of the chain, and the ECS system.
//
// The solvers work on a Problem: a scratch copy of the pose's angles and rigid
// world transforms of only the joints that matter — the effector's ancestors and,
// for pin_feet chains, the feet's — so a trial angle costs a handful of 3×3
// products rather than a whole-body update. compute_pose writes the real pose once
// at the end.
#include "systems/reach.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "ecs/error.hpp"
#include "systems/keyframe.hpp"
#include "systems/skeleton.hpp"

namespace simhuman::systems {

namespace {

// A rotation and translation: p -> r·p + t (model-to-world transforms here are rigid).
struct Rigid {
  glm::mat3 r{1.0f};
  glm::vec3 t{0.0f};
};
Rigid operator*(const Rigid& a, const Rigid& b) { return {a.r * b.r, a.r * b.t + a.t}; }
glm::vec3 apply(const Rigid& a, glm::vec3 p) { return a.r * p + a.t; }

// Rx(a.x)·Ry(a.y)·Rz(a.z), the joint convention of systems::joint_local_matrix.
glm::mat3 euler_matrix(glm::vec3 a) {
  const float sa = std::sin(a.x), ca = std::cos(a.x);
  const float sb = std::sin(a.y), cb = std::cos(a.y);
  const float sc = std::sin(a.z), cc = std::cos(a.z);
  glm::mat3 m;  // columns
  m[0] = glm::vec3(cb * cc, ca * sc + sa * sb * cc, sa * sc - ca * sb * cc);
  m[1] = glm::vec3(-cb * sc, ca * cc - sa * sb * sc, sa * cc + ca * sb * sc);
  m[2] = glm::vec3(sb, -sa * cb, ca * cb);
  return m;
}

// The smallest rotation taking unit vector u to unit vector w.
glm::quat rotation_between(glm::vec3 u, glm::vec3 w) {
  const float c = glm::dot(u, w);
  if (c < -1.0f + 1e-6f) {
    const glm::vec3 p = std::abs(u.x) < 0.9f ? glm::cross(u, glm::vec3(1, 0, 0)) : glm::cross(u, glm::vec3(0, 1, 0));
    return glm::angleAxis(std::numbers::pi_v<float>, glm::normalize(p));
  }
  const float s = std::sqrt(2.0f * (1.0f + c));
  const glm::vec3 a = glm::cross(u, w) / s;
  return glm::normalize(glm::quat(0.5f * s, a.x, a.y, a.z));
}

constexpr float kMaxTurn = 1.0f;  // radians: CCD's largest turn of one joint per step

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Effective limits of a link: both the joint's and its mirror's.
void link_limits(const SkeletonLayout& l, const ChainLink& k, glm::vec3& lo, glm::vec3& hi) {
  lo = l.min[k.joint];
  hi = l.max[k.joint];
  if (k.mirror >= 0) {
    lo = glm::max(lo, l.min[static_cast<std::size_t>(k.mirror)]);
    hi = glm::min(hi, l.max[static_cast<std::size_t>(k.mirror)]);
  }
}

// Angles within [lo, hi] whose rotation is closest to q. A rotation has two Euler
// branches, (a, b, c) and (a + π, π − b, c + π), each with ±2π shifts per axis;
// the branch nearest the current angles may be out of range where the other is
// not, so each candidate is shifted into range as far as it goes, clamped, and the
// one whose rotation is nearest q wins (ties: nearest the current angles).
glm::vec3 limited_angles(const glm::quat& q, glm::vec3 near, glm::vec3 lo, glm::vec3 hi) {
  constexpr float kPi = std::numbers::pi_v<float>, k2Pi = 2 * kPi;
  const glm::vec3 e = rotation_angles(q, near);
  const glm::vec3 branches[2] = {e, glm::vec3(e.x + kPi, kPi - e.y, e.z + kPi)};
  glm::vec3 best = glm::clamp(e, lo, hi);
  float best_err = 2, best_near = std::numeric_limits<float>::infinity();
  for (glm::vec3 b : branches) {
    glm::vec3 c;
    for (int d = 0; d < 3; ++d) {
      // The shift that leaves the angle nearest the range (then nearest `near`).
      float pick = b[d], pick_out = std::numeric_limits<float>::infinity();
      for (int k = -2; k <= 2; ++k) {
        const float v = b[d] + float(k) * k2Pi;
        const float out = std::max(lo[d] - v, 0.0f) + std::max(v - hi[d], 0.0f);
        if (out < pick_out - 1e-6f || (out <= pick_out + 1e-6f && std::abs(v - near[d]) < std::abs(pick - near[d])))
          pick = v, pick_out = out;
      }
      c[d] = std::clamp(pick, lo[d], hi[d]);
    }
    const float err = 1.0f - std::abs(glm::dot(joint_rotation(c), q));
    const float dn = glm::length(c - near);
    if (err < best_err - 1e-7f || (err <= best_err + 1e-7f && dn < best_near)) best = c, best_err = err, best_near = dn;
  }
  return best;
}

bool is_ancestor_or_self(const SkeletonLayout& l, std::size_t a, std::size_t j) {
  return a <= j && j < l.subtree_end[a];
}

// One reach problem: a chain on a pose under a root, towards a target.
class Problem {
 public:
  struct Link {
    std::uint16_t joint = 0;
    std::int16_t mirror = -1;
    glm::vec3 lo{0.0f}, hi{0.0f};
    bool moves_effector = false;  // the joint is an ancestor of the effector
    bool moves_feet = false;      // pin_feet, and the joint or its mirror is an ancestor of a foot
  };

  std::vector<glm::vec3> ang;    // every joint's angles (the chain's change)
  bool best_branch = false;      // turn(): pick the Euler branch that best survives the limits
  std::vector<Link> links;
  glm::vec3 target{0.0f};
  glm::vec3 anchor[2] = {glm::vec3(0.0f), glm::vec3(0.0f)};

  // locked (optional, one per joint): joints that must not turn (Joint::fixed).
  Problem(const SkeletonLayout& layout, const ReachChain& chain, const glm::mat4& root, glm::vec3 tgt,
          std::span<const glm::vec3> angles, std::span<const std::uint8_t> locked = {})
      : ang(angles.begin(), angles.end()), target(tgt), l_(layout), c_(chain), world_(layout.size()) {
    root_.r = glm::mat3(root);
    root_.t = glm::vec3(root[3]);
    const std::size_t n = layout.size();
    std::vector<std::uint8_t> on_path(n, 0);
    auto mark = [&](std::size_t j) {
      for (int k = static_cast<int>(j); k >= 0; k = l_.parents[static_cast<std::size_t>(k)])
        on_path[static_cast<std::size_t>(k)] = 1;
    };
    mark(chain.effector);
    if (chain.pin_feet) mark(chain.feet[0]), mark(chain.feet[1]);
    for (std::size_t j = 0; j < n; ++j)
      if (on_path[j]) path_.push_back(static_cast<std::uint16_t>(j));
    for (const ChainLink& k : chain.links) {
      Link x;
      x.joint = k.joint;
      x.mirror = k.mirror;
      link_limits(layout, k, x.lo, x.hi);
      const bool lock = !locked.empty() && (locked[k.joint] || (k.mirror >= 0 && locked[std::size_t(k.mirror)]));
      if (lock) x.lo = x.hi = ang[k.joint];  // held where it is; its mirror follows it
      x.moves_effector = is_ancestor_or_self(layout, k.joint, chain.effector);
      if (chain.pin_feet)
        for (std::size_t f : {chain.feet[0], chain.feet[1]})
          x.moves_feet = x.moves_feet || affects(k, f);
      links.push_back(x);
      // Start inside the limits, the mirror on the same angles.
      set(x, glm::clamp(ang[k.joint], x.lo, x.hi));
    }
    update_all();
    if (chain.pin_feet) anchor[0] = foot(0), anchor[1] = foot(1);
  }

  const SkeletonLayout& layout() const { return l_; }
  const ReachChain& chain() const { return c_; }
  const Rigid& root() const { return root_; }
  const Rigid& world(std::size_t j) const { return world_[j]; }
  const Rigid& parent_world(std::size_t j) const {
    const int p = l_.parents[j];
    return p < 0 ? root_ : world_[static_cast<std::size_t>(p)];
  }

  void set(const Link& x, glm::vec3 a) {
    ang[x.joint] = a;
    if (x.mirror >= 0) ang[static_cast<std::size_t>(x.mirror)] = a;
  }
  bool affects(const ChainLink& k, std::size_t j) const {
    return is_ancestor_or_self(l_, k.joint, j) ||
           (k.mirror >= 0 && is_ancestor_or_self(l_, static_cast<std::size_t>(k.mirror), j));
  }

  void update_all() {
    for (std::uint16_t j : path_) compute(j);
  }
  // After x's angles changed: recompute the path joints below x (and its mirror).
  void update(const Link& x) {
    const std::size_t a = x.joint, ae = l_.subtree_end[a];
    const std::size_t m = x.mirror >= 0 ? static_cast<std::size_t>(x.mirror) : SIZE_MAX;
    const std::size_t me = x.mirror >= 0 ? l_.subtree_end[m] : 0;
    for (std::uint16_t j : path_)
      if ((a <= j && j < ae) || (m <= j && j < me)) compute(j);
  }

  // A foot's ankle (its joint centre), world, before the pin correction.
  glm::vec3 foot(int f) const {
    const std::size_t j = c_.feet[f];
    return apply(world_[j], l_.centres[j]);
  }
  // The root translation (world) that brings the feet back to their anchors on
  // average: the two feet get the same angles, so they move (almost) alike.
  glm::vec3 pin_offset() const {
    if (!c_.pin_feet) return glm::vec3(0.0f);
    return 0.5f * ((anchor[0] - foot(0)) + (anchor[1] - foot(1)));
  }
  // The effector point, world, after the pin correction.
  glm::vec3 effector() const { return apply(world_[c_.effector], c_.effector_point) + pin_offset(); }
  float distance() const { return glm::length(effector() - target); }
  // A joint's centre of rotation, world, after the pin correction.
  glm::vec3 centre(std::size_t j) const { return apply(world_[j], l_.centres[j]) + pin_offset(); }

  // The point about which turning link x swings the effector (see reach.hpp): the
  // joint centre for an arm joint; for a leg joint with the feet pinned, the
  // correction −(R−I)·d, d = the mean of (ankle − joint centre) over the feet it
  // moves, makes it the effector shifted by d (or, for a joint that moves both, its
  // centre shifted by d). Returns false when turning x cannot move the effector.
  bool pivot(const Link& x, glm::vec3& c) const {
    glm::vec3 d(0.0f);
    bool feet = false;
    if (c_.pin_feet && x.moves_feet)
      for (int f = 0; f < 2; ++f) {
        const std::size_t fj = c_.feet[f];
        std::size_t k = SIZE_MAX;
        if (is_ancestor_or_self(l_, x.joint, fj)) k = x.joint;
        else if (x.mirror >= 0 && is_ancestor_or_self(l_, std::size_t(x.mirror), fj)) k = std::size_t(x.mirror);
        if (k == SIZE_MAX) continue;
        d += 0.5f * (foot(f) - apply(world_[k], l_.centres[k]));
        feet = true;
      }
    if (x.moves_effector) {
      c = centre(x.joint) + d;
      return true;
    }
    if (!feet) return false;
    c = effector() + d;
    return true;
  }

  // Turns link x by the world rotation q (applied after its current world
  // rotation), projected onto its angles and limits. Returns the new angles.
  glm::vec3 turn(const Link& x, const glm::quat& q) {
    const glm::quat rp = glm::quat_cast(parent_world(x.joint).r);
    const glm::quat local = glm::inverse(rp) * q * rp * joint_rotation(ang[x.joint]);
    const glm::quat ql = glm::normalize(local);
    const glm::vec3 a = best_branch ? limited_angles(ql, ang[x.joint], x.lo, x.hi)
                                    : glm::clamp(rotation_angles(ql, ang[x.joint]), x.lo, x.hi);
    set(x, a);
    update(x);
    return a;
  }

  // Turns link x so the line from its pivot through `from` points through `to`.
  void aim(const Link& x, glm::vec3 pivot, glm::vec3 from, glm::vec3 to) {
    const glm::vec3 u = from - pivot, w = to - pivot;
    const float lu = glm::length(u), lw = glm::length(w);
    if (lu < 1e-6f || lw < 1e-6f) return;
    glm::quat q = rotation_between(u / lu, w / lw);
    if (q.w >= 1.0f) return;  // too small a turn to represent
    // At most kMaxTurn per joint and step: a full turn swings a limb into its
    // limits (it points the effector at the target by the shortest way round, often
    // behind the body) where the sweep then sticks; a damped one lets the joints
    // after it share the motion. 1 rad: 99% of random targets against 97% undamped.
    const float angle = 2 * std::acos(std::min(1.0f, q.w));
    if (angle > kMaxTurn) q = glm::angleAxis(kMaxTurn, glm::normalize(glm::vec3(q.x, q.y, q.z)));
    turn(x, q);
  }

  // Like aim, then twists about the new bone direction so the point after
  // (from2) turns towards to2 as far as a turn about that axis can: positions do not
  // fix a bone's twist, but the next joint's hinge plane depends on it.
  void aim2(const Link& x, glm::vec3 pivot, glm::vec3 from, glm::vec3 to, glm::vec3 from2, glm::vec3 to2) {
    const glm::vec3 u = from - pivot, w = to - pivot;
    const float lu = glm::length(u), lw = glm::length(w);
    if (lu < 1e-6f || lw < 1e-6f) return;
    const glm::vec3 axis = w / lw;
    glm::quat q = rotation_between(u / lu, axis);
    glm::vec3 s = q * (from2 - pivot), t = to2 - pivot;
    s -= axis * glm::dot(s, axis);
    t -= axis * glm::dot(t, axis);
    const float ls = glm::length(s), lt = glm::length(t);
    if (ls > 1e-3f && lt > 1e-3f) {
      s /= ls, t /= lt;
      const float angle = std::atan2(glm::dot(glm::cross(s, t), axis), glm::dot(s, t));
      q = glm::angleAxis(angle, axis) * q;
    }
    if (q.w >= 1.0f) return;
    turn(x, q);
  }

  // Writes the result into a pose: the chain's angles, then its world matrices
  // (only the chain's subtrees unless the root moved to pin the feet).
  void write(SkeletonPose& pose, const glm::mat4& root) const {
    std::size_t from = SIZE_MAX, to = 0;
    for (const Link& x : links) {
      for (int k : {int(x.joint), int(x.mirror)}) {
        if (k < 0) continue;
        pose.angles[std::size_t(k)] = ang[std::size_t(k)];
        from = std::min(from, std::size_t(k));
        to = std::max(to, std::size_t(l_.subtree_end[std::size_t(k)]));
      }
    }
    if (c_.pin_feet) {
      compute_pose(l_, pose, glm::translate(glm::mat4(1.0f), pin_offset()) * root);
    } else if (from < to) {
      compute_pose(l_, pose, root, from, to);
    }
  }

 private:
  void compute(std::size_t j) {
    const glm::mat3 r = euler_matrix(ang[j]);
    const glm::vec3 c = l_.centres[j];
    world_[j] = parent_world(j) * Rigid{r, c - r * c};
  }

  const SkeletonLayout& l_;
  const ReachChain& c_;
  Rigid root_;
  std::vector<Rigid> world_;         // valid on path_
  std::vector<std::uint16_t> path_;  // ancestors of the effector (and feet), ascending
};

// ---- the adaptive search (Design §7) -------------------------------------------

struct AdaptiveState {
  std::vector<glm::vec3>& step;
  std::vector<glm::vec3>& last_dir;
  float max_step, min_step;
};

void reset_adaptive(std::size_t links, float max_step, std::vector<glm::vec3>& step, std::vector<glm::vec3>& dir) {
  step.assign(links, glm::vec3(max_step));
  dir.assign(links, glm::vec3(0.0f));
}

// Runs up to max_iterations sweeps; returns how many ran.
int adaptive_iterate(Problem& pr, AdaptiveState& s, int max_iterations, float tolerance) {
  if (s.step.size() != pr.links.size() || s.last_dir.size() != pr.links.size())
    reset_adaptive(pr.links.size(), s.max_step, s.step, s.last_dir);
  float best = pr.distance();
  int it = 0;
  while (it < max_iterations && !(best <= tolerance)) {
    ++it;
    bool improved = false, all_min = true;
    for (std::size_t li = 0; li < pr.links.size(); ++li) {
      const Problem::Link& x = pr.links[li];
      if (!x.moves_effector && !x.moves_feet) continue;
      for (int d = 0; d < 3; ++d) {
        if (!(x.hi[d] > x.lo[d])) continue;
        float& v = s.step[li][d];
        float& last = s.last_dir[li][d];
        const glm::vec3 cur = pr.ang[x.joint];
        glm::vec3 plus = cur, minus = cur;
        plus[d] = std::min(cur[d] + v, x.hi[d]);
        minus[d] = std::max(cur[d] - v, x.lo[d]);
        const float inf = std::numeric_limits<float>::infinity();
        float cp = inf, cm = inf;
        int holds = 0;  // which state the scratch world holds: +1, -1 or 0 (cur)
        if (plus[d] != cur[d]) pr.set(x, plus), pr.update(x), cp = pr.distance(), holds = 1;
        if (minus[d] != cur[d]) pr.set(x, minus), pr.update(x), cm = pr.distance(), holds = -1;
        int dir = 0;
        if (cp < best && cp <= cm) dir = 1;
        else if (cm < best) dir = -1;
        if (dir == 0) {
          v *= 0.5f;
          if (holds != 0) pr.set(x, cur), pr.update(x);
        } else {
          // The joint "shakes" when the better direction flips: approach finer.
          if (last != 0 && float(dir) != last) v *= 0.5f;
          else v = std::min(v * 1.5f, s.max_step);
          last = float(dir);
          best = dir > 0 ? cp : cm;
          improved = true;
          if (holds != dir) pr.set(x, dir > 0 ? plus : minus), pr.update(x);
        }
        v = std::max(v, s.min_step);
        all_min = all_min && v <= s.min_step;
      }
    }
    // A local minimum at the finest step: further sweeps change nothing.
    if (!improved && all_min) break;
  }
  return it;
}

// ---- CCD and FABRIK ---------------------------------------------------------------

// Order for CCD: the effector's own joints tip first, then the legs tip first.
std::vector<std::size_t> ccd_order(const Problem& pr) {
  std::vector<std::size_t> arm, legs;
  for (std::size_t i = 0; i < pr.links.size(); ++i) {
    if (pr.links[i].moves_effector) arm.push_back(i);
    else if (pr.links[i].moves_feet) legs.push_back(i);
  }
  auto by_joint_desc = [&](std::size_t a, std::size_t b) { return pr.links[a].joint > pr.links[b].joint; };
  std::sort(arm.begin(), arm.end(), by_joint_desc);
  std::sort(legs.begin(), legs.end(), by_joint_desc);
  arm.insert(arm.end(), legs.begin(), legs.end());
  return arm;
}

void ccd_sweep(Problem& pr, const std::vector<std::size_t>& order) {
  for (std::size_t i : order) {
    const Problem::Link& x = pr.links[i];
    glm::vec3 c;
    if (!pr.pivot(x, c)) continue;
    pr.aim(x, c, pr.effector(), pr.target);
  }
}

int ccd_iterate(Problem& pr, int max_iterations, float tolerance) {
  const std::vector<std::size_t> order = ccd_order(pr);
  int it = 0;
  float last = pr.distance();
  while (it < max_iterations && !(last <= tolerance)) {
    ++it;
    ccd_sweep(pr, order);
    const float d = pr.distance();
    if (!(d < last - 1e-7f) && it > 1) {
      last = d;
      break;  // no progress: a fixed point of the projected sweep
    }
    last = d;
  }
  return it;
}

int fabrik_iterate(Problem& pr, int max_iterations, float tolerance) {
  // The positional chain: the effector's joints in order from the base, then the effector point.
  std::vector<std::size_t> arm, legs;
  for (std::size_t i = 0; i < pr.links.size(); ++i) {
    if (pr.links[i].moves_effector) arm.push_back(i);
    else if (pr.links[i].moves_feet) legs.push_back(i);
  }
  std::sort(arm.begin(), arm.end(), [&](std::size_t a, std::size_t b) { return pr.links[a].joint < pr.links[b].joint; });
  std::sort(legs.begin(), legs.end(), [&](std::size_t a, std::size_t b) { return pr.links[a].joint > pr.links[b].joint; });
  const std::size_t n = arm.size();
  std::vector<glm::vec3> p(n + 1);
  std::vector<float> len(n);
  auto positions = [&] {
    for (std::size_t i = 0; i < n; ++i) p[i] = pr.centre(pr.links[arm[i]].joint);
    p[n] = pr.effector();
  };
  const std::vector<std::size_t> order = ccd_order(pr);
  int it = 0;
  float best = pr.distance();
  std::vector<glm::vec3> best_ang = pr.ang;
  int stalled = 0;
  while (it < max_iterations && !(best <= tolerance)) {
    ++it;
    if (stalled > 0) {
      ccd_sweep(pr, order);
    } else {
    // Legs: swing the body about their virtual pivots towards the target (CCD step).
    ccd_sweep(pr, legs);
    if (n > 0) {
      positions();
      for (std::size_t i = 0; i < n; ++i) len[i] = glm::length(p[i + 1] - p[i]);
      const glm::vec3 base = p[0];
      // Backward: from the target to the base.
      p[n] = pr.target;
      for (std::size_t i = n; i-- > 0;) {
        const glm::vec3 d = p[i] - p[i + 1];
        const float l = glm::length(d);
        if (l > 1e-9f) p[i] = p[i + 1] + d * (len[i] / l);
      }
      // Forward: from the base back out.
      p[0] = base;
      for (std::size_t i = 0; i < n; ++i) {
        const glm::vec3 d = p[i + 1] - p[i];
        const float l = glm::length(d);
        if (l > 1e-9f) p[i + 1] = p[i] + d * (len[i] / l);
      }
      // Back to angles from the base: turn each joint so the next chain point
      // (under the angles so far) lies on the line to its solved position.
      auto point = [&](std::size_t k) { return k < n ? pr.centre(pr.links[arm[k]].joint) : pr.effector(); };
      for (std::size_t i = 0; i < n; ++i) {
        const Problem::Link& x = pr.links[arm[i]];
        const glm::vec3 c = pr.centre(x.joint);
        if (i + 1 < n) pr.aim2(x, c, point(i + 1), p[i + 1], point(i + 2), p[i + 2]);
        else pr.aim(x, c, point(i + 1), p[i + 1]);
      }
    }
    }
    const float d = pr.distance();
    if (d < best - 1e-6f) {
      best = d;
      best_ang = pr.ang;
      stalled = 0;
    } else {
      ++stalled;
    }
    if (stalled >= 10) break;
  }
  pr.ang = best_ang;
  pr.update_all();
  return it;
}

class AdaptiveSolver final : public ReachSolver {
 public:
  ReachResult solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root, const ReachChain& chain,
                    glm::vec3 target, int max_iterations, float tolerance) override;
};
class CcdSolver final : public ReachSolver {
 public:
  ReachResult solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root, const ReachChain& chain,
                    glm::vec3 target, int max_iterations, float tolerance) override;
};
class FabrikSolver final : public ReachSolver {
 public:
  ReachResult solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root, const ReachChain& chain,
                    glm::vec3 target, int max_iterations, float tolerance) override;
};

void check_solve_input(const SkeletonLayout& layout, const SkeletonPose& pose, const ReachChain& chain,
                       glm::vec3 target) {
  validate_chain(layout, chain);
  if (pose.angles.size() != layout.size() || pose.world.size() != layout.size())
    throw std::invalid_argument("ReachSolver::solve: the pose has " + std::to_string(pose.angles.size()) +
                                " angles and " + std::to_string(pose.world.size()) + " matrices, expected " +
                                std::to_string(layout.size()) + " of each");
  if (!finite(target)) throw std::invalid_argument("ReachSolver::solve: expected a finite target");
}

ReachResult finish(const Problem& pr, SkeletonPose& pose, const glm::mat4& root, int iterations, float tolerance) {
  pr.write(pose, root);
  ReachResult r;
  r.distance = pr.distance();
  r.reached = r.distance <= tolerance;
  r.iterations = iterations;
  r.root_offset = pr.pin_offset();
  return r;
}

// The solver of `kind` over a problem; the adaptive one with the given state.
int iterate(ReachSolverKind kind, Problem& pr, AdaptiveState* s, int max_iterations, float tolerance) {
  switch (kind) {
    case ReachSolverKind::adaptive: return adaptive_iterate(pr, *s, max_iterations, tolerance);
    case ReachSolverKind::ccd: return ccd_iterate(pr, max_iterations, tolerance);
    case ReachSolverKind::fabrik: return fabrik_iterate(pr, max_iterations, tolerance);
  }
  throw std::invalid_argument("reach: unknown solver kind " + std::to_string(int(kind)));
}

}  // namespace

ReachResult AdaptiveSolver::solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root,
                                  const ReachChain& chain, glm::vec3 target, int max_iterations, float tolerance) {
  check_solve_input(layout, pose, chain, target);
  Problem pr(layout, chain, root, target, pose.angles);
  std::vector<glm::vec3> step, dir;
  const ReachGoal defaults;
  reset_adaptive(pr.links.size(), defaults.max_step, step, dir);
  AdaptiveState s{step, dir, defaults.max_step, defaults.min_step};
  return finish(pr, pose, root, adaptive_iterate(pr, s, max_iterations, tolerance), tolerance);
}

ReachResult CcdSolver::solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root,
                             const ReachChain& chain, glm::vec3 target, int max_iterations, float tolerance) {
  check_solve_input(layout, pose, chain, target);
  Problem pr(layout, chain, root, target, pose.angles);
  return finish(pr, pose, root, ccd_iterate(pr, max_iterations, tolerance), tolerance);
}

ReachResult FabrikSolver::solve(const SkeletonLayout& layout, SkeletonPose& pose, const glm::mat4& root,
                                const ReachChain& chain, glm::vec3 target, int max_iterations, float tolerance) {
  check_solve_input(layout, pose, chain, target);
  Problem pr(layout, chain, root, target, pose.angles);
  pr.best_branch = true;
  return finish(pr, pose, root, fabrik_iterate(pr, max_iterations, tolerance), tolerance);
}

std::unique_ptr<ReachSolver> make_reach_solver(ReachSolverKind kind) {
  switch (kind) {
    case ReachSolverKind::adaptive: return std::make_unique<AdaptiveSolver>();
    case ReachSolverKind::ccd: return std::make_unique<CcdSolver>();
    case ReachSolverKind::fabrik: return std::make_unique<FabrikSolver>();
  }
  throw std::invalid_argument("make_reach_solver: unknown solver kind " + std::to_string(int(kind)) +
                              " (expected adaptive, ccd or fabrik)");
}

const char* reach_solver_name(ReachSolverKind kind) {
  switch (kind) {
    case ReachSolverKind::adaptive: return "adaptive";
    case ReachSolverKind::ccd: return "ccd";
    case ReachSolverKind::fabrik: return "fabrik";
  }
  return "unknown";
}

// ---- chains -----------------------------------------------------------------------

ReachChain arm_chain(const BodyModel& body, Side side, bool with_legs) {
  auto joint = [&](const std::string& name) -> std::uint16_t {
    const int j = body.find_joint(name);
    if (j < 0)
      throw std::invalid_argument("arm_chain: body '" + body.name + "' has no joint '" + name +
                                  "' (expected the Design Fig. 4.2 joint names)");
    return static_cast<std::uint16_t>(j);
  };
  const std::string s = side == Side::left ? "Left_" : "Right_";
  ReachChain c;
  for (const char* name : {"Abdomen", "Chest"}) c.links.push_back({joint(name), -1});
  c.links.push_back({joint(s + "Shoulder"), -1});
  c.links.push_back({joint(s + "Forearm"), -1});
  c.effector = joint(s + "Hand");
  const JointDef& hand = body.joints[c.effector];
  const int mesh = hand.mesh >= 0 ? hand.mesh : body.find_mesh(hand.name);
  if (mesh < 0 || body.meshes[std::size_t(mesh)].positions.empty())
    throw std::invalid_argument("arm_chain: body '" + body.name + "' has no mesh with vertices for joint '" +
                                hand.name + "' (expected the hand's segment, whose centre is the palm point)");
  glm::dvec3 sum(0.0);
  for (glm::vec3 v : body.meshes[std::size_t(mesh)].positions) sum += glm::dvec3(v);
  c.effector_point = glm::vec3(sum / double(body.meshes[std::size_t(mesh)].positions.size()));
  if (with_legs) {
    c.links.push_back({joint("Left_Thigh"), static_cast<std::int16_t>(joint("Right_Thigh"))});
    c.links.push_back({joint("Left_Shin"), static_cast<std::int16_t>(joint("Right_Shin"))});
    c.pin_feet = true;
    c.feet[0] = joint("Left_Foot");
    c.feet[1] = joint("Right_Foot");
  }
  return c;
}

void validate_chain(const SkeletonLayout& layout, const ReachChain& chain) {
  const std::size_t n = layout.size();
  auto in_range = [&](long j, const char* what) {
    if (j < 0 || static_cast<std::size_t>(j) >= n)
      throw std::invalid_argument(std::string("reach chain: ") + what + " " + std::to_string(j) +
                                  " is not a joint of the body (expected 0.." + std::to_string(long(n) - 1) + ")");
  };
  in_range(chain.effector, "effector");
  if (!finite(chain.effector_point)) throw std::invalid_argument("reach chain: expected a finite effector point");
  if (chain.pin_feet) in_range(chain.feet[0], "foot"), in_range(chain.feet[1], "foot");
  for (const ChainLink& k : chain.links) {
    in_range(k.joint, "link joint");
    if (k.mirror != -1) in_range(k.mirror, "mirror joint");
    glm::vec3 lo, hi;
    link_limits(layout, k, lo, hi);
    for (int d = 0; d < 3; ++d)
      if (lo[d] > hi[d])
        throw std::invalid_argument("reach chain: joint " + std::to_string(k.joint) + " and its mirror " +
                                    std::to_string(k.mirror) + " have no common range on axis " +
                                    std::string(1, char('x' + d)) + " (expected overlapping limits)");
  }
}

glm::vec3 effector_position(const SkeletonLayout& layout, const SkeletonPose& pose, const ReachChain& chain) {
  if (chain.effector >= layout.size() || pose.world.size() != layout.size())
    throw std::invalid_argument("effector_position: the chain's effector or the pose does not match the layout");
  return glm::vec3(pose.world[chain.effector] * glm::vec4(chain.effector_point, 1.0f));
}

// ---- the ECS side -----------------------------------------------------------------

void reach_system(ecs::Query<const Person, const RootTransform, ReachGoal> goals, ecs::Query<Joint> joints,
                  ecs::Query<const JointTransform> transforms) {
  goals.par_each(
      [&](const Person& p, const RootTransform& r, ReachGoal& g) {
        if (!g.active || !g.chain || !p.body) return;
        if (!g.layout) g.layout = make_skeleton_layout(p.body->model);
        const SkeletonLayout& layout = *g.layout;
        const ReachChain& chain = *g.chain;
        const std::size_t n = layout.size();
        if (p.joints.size() != n) throw ecs::Error("reach_system: a person's joint list does not match its body");
        validate_chain(layout, chain);
        if (!finite(g.target)) throw std::invalid_argument("reach_system: a ReachGoal has a non-finite target");
        thread_local std::vector<glm::vec3> angles;
        thread_local std::vector<std::uint8_t> locked;
        angles.resize(n);
        locked.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          const Joint& jt = joints.get<Joint>(p.joints[i]);
          angles[i] = jt.angles;
          locked[i] = jt.fixed ? 1 : 0;
        }
        Problem pr(layout, chain, root_matrix(r), g.target, angles, locked);
        if (chain.pin_feet) {
          if (!g.anchored) {
            for (int f = 0; f < 2; ++f) {
              const std::size_t fj = chain.feet[f];
              const JointTransform* t = transforms.try_get<const JointTransform>(p.joints[fj]);
              g.feet_anchor[f] = t ? glm::vec3(t->world * glm::vec4(layout.centres[fj], 1.0f)) : pr.anchor[f];
            }
            g.anchored = true;
          }
          pr.anchor[0] = g.feet_anchor[0];
          pr.anchor[1] = g.feet_anchor[1];
        }
        AdaptiveState s{g.step, g.last_dir, g.max_step, g.min_step};
        const int it = iterate(g.solver, pr, &s, g.iterations_per_tick, g.tolerance);
        for (const Problem::Link& x : pr.links) {
          joints.get<Joint>(p.joints[x.joint]).set_angles(pr.ang[x.joint]);
          if (x.mirror >= 0) joints.get<Joint>(p.joints[std::size_t(x.mirror)]).set_angles(pr.ang[x.joint]);
        }
        g.root_offset = pr.pin_offset();
        g.result.distance = pr.distance();
        g.result.reached = g.result.distance <= g.tolerance;
        g.result.iterations = it;
        g.result.root_offset = g.root_offset;
      },
      4);
}

void reach_root_system(ecs::Query<ReachGoal, RootTransform> goals) {
  goals.each([](ReachGoal& g, RootTransform& r) {
    r.translation += g.root_offset;
    g.root_offset = glm::vec3(0.0f);
  });
}

void start_reach(ecs::World& w, ecs::Entity person, glm::vec3 target, std::shared_ptr<const ReachChain> chain,
                 ReachSolverKind solver) {
  const Person* p = w.try_get<Person>(person);
  if (!p) throw ecs::Error("start_reach: " + w.describe(person) + " is not a person");
  if (!chain) throw std::invalid_argument("start_reach: expected a reach chain, got null");
  if (!finite(target)) throw std::invalid_argument("start_reach: expected a finite target");
  if (int(solver) > int(ReachSolverKind::fabrik))
    throw std::invalid_argument("start_reach: unknown solver kind (expected adaptive, ccd or fabrik)");
  if (ReachGoal* g = w.try_get<ReachGoal>(person); g && g->chain == chain && g->solver == solver && g->layout) {
    g->target = target;
    g->active = true;
    return;
  }
  const Skeleton* sk = w.try_get<Skeleton>(person);
  std::shared_ptr<const SkeletonLayout> layout = sk && sk->layout ? sk->layout : make_skeleton_layout(p->body->model);
  validate_chain(*layout, *chain);
  ReachGoal g;
  g.target = target;
  g.chain = std::move(chain);
  g.solver = solver;
  g.layout = std::move(layout);
  reset_adaptive(g.chain->links.size(), g.max_step, g.step, g.last_dir);
  w.set<ReachGoal>(person, std::move(g));
}

void stop_reach(ecs::World& w, ecs::Entity person) {
  if (!w.try_get<Person>(person)) throw ecs::Error("stop_reach: " + w.describe(person) + " is not a person");
  w.remove<ReachGoal>(person);
}

}  // namespace simhuman::systems
