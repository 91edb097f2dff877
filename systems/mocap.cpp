// Retargeting motion capture onto a body (systems/mocap.hpp). Everything here is
// done in double: the capture's rotations are chained over up to a dozen joints and
// then split back into Euler angles, where float rounding shows as jitter.
#include "systems/mocap.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "systems/keyframe.hpp"
#include "systems/skeleton.hpp"

namespace simhuman::systems {

namespace {

using glm::dmat3;
using glm::dquat;
using glm::dvec3;

constexpr double kDegree = std::numbers::pi / 180;
constexpr double kClampCount = 0.05;   // rad (3°): a clamp beyond rounding and capture noise
constexpr float kSkateHeight = 0.02f;  // m, as FootSkate::threshold

// ---------------------------------------------------------------------------
// Names and conventions.

std::string normalised(std::string_view name) {
  const std::size_t colon = name.rfind(':');
  if (colon != std::string_view::npos) name.remove_prefix(colon + 1);
  std::string out;
  for (char c : name) {
    if (c == '_' || c == '-' || c == '.' || c == ' ') continue;
    out += (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  }
  return out;
}

struct Convention {
  const char* name;
  const char* left;  // side prefix of the normalised capture names
  const char* right;
  // Capture suffixes (after the side prefix) for the body's Collar, Shoulder,
  // Forearm, Hand, Thigh, Shin and Foot; '|' separates alternatives.
  std::array<const char*, 7> limbs;
  const char* neck;  // '|'-separated, first present wins
  const char* head;
  bool spine_by_name;  // Abdomen and Chest by their own names (else by height)
};

constexpr std::array<const char*, 7> kBodyLimbs{"Collar", "Shoulder", "Forearm", "Hand", "Thigh", "Shin", "Foot"};

constexpr std::array<Convention, 4> kConventions{{
    {"simhuman",
     "left",
     "right",
     {"collar", "shoulder", "forearm", "hand", "thigh", "shin", "foot"},
     "neck",
     "head",
     true},
    {"mixamo", "left", "right", {"shoulder", "arm", "forearm", "hand", "upleg", "leg", "foot"}, "neck", "head", false},
    {"cmu", "left", "right", {"collar", "shoulder", "elbow", "wrist", "hip", "knee", "ankle"}, "neck", "head", false},
    {"hanim",
     "l",
     "r",
     {"sternoclavicular", "shoulder", "elbow", "wrist", "hip", "knee", "ankle|talocrural"},
     "vc7|vc6|vc5|vc4|vc3|vc2|vc1|neck",
     "skullbase|head",
     false},
}};

std::vector<std::string> split_alternatives(const char* s) {
  std::vector<std::string> out;
  std::string cur;
  for (const char* p = s; *p; ++p) {
    if (*p == '|') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += *p;
    }
  }
  out.push_back(cur);
  return out;
}

using NameIndex = std::unordered_map<std::string, int>;

NameIndex index_names(const BvhMotion& m) {
  NameIndex idx;
  for (std::size_t i = 0; i < m.joints.size(); ++i) idx.emplace(normalised(m.joints[i].name), static_cast<int>(i));
  return idx;
}

int find_any(const NameIndex& idx, const std::string& prefix, const char* alternatives) {
  for (const std::string& a : split_alternatives(alternatives)) {
    const auto it = idx.find(prefix + a);
    if (it != idx.end()) return it->second;
  }
  return -1;
}

// ---------------------------------------------------------------------------
// The capture's kinematics.

dvec3 axis_of(BvhChannel c) {
  switch (c) {
    case BvhChannel::x_position:
    case BvhChannel::x_rotation:
      return {1, 0, 0};
    case BvhChannel::y_position:
    case BvhChannel::y_rotation:
      return {0, 1, 0};
    default:
      return {0, 0, 1};
  }
}

bool is_rotation(BvhChannel c) { return c >= BvhChannel::x_rotation; }

// Global rotations and positions of every capture joint at frame `frame` (the rest
// pose when frame < 0).
void capture_pose(const BvhMotion& m, long frame, std::vector<dquat>& q, std::vector<dvec3>& p) {
  q.resize(m.joints.size());
  p.resize(m.joints.size());
  for (std::size_t i = 0; i < m.joints.size(); ++i) {
    const BvhJoint& j = m.joints[i];
    dquat r(1, 0, 0, 0);
    dvec3 t(j.offset);
    if (frame >= 0)
      for (std::size_t c = 0; c < j.channels.size(); ++c) {
        const double v = m.value(static_cast<std::size_t>(frame), j.first_channel + c);
        if (is_rotation(j.channels[c]))
          r = r * glm::angleAxis(v * kDegree, axis_of(j.channels[c]));
        else
          t += v * axis_of(j.channels[c]);
      }
    if (j.parent < 0) {
      q[i] = r;
      p[i] = t;
    } else {
      const auto pi = static_cast<std::size_t>(j.parent);
      q[i] = q[pi] * r;
      p[i] = p[pi] + q[pi] * t;
    }
  }
}

// The capture points of joint b's subtree (joints and end sites), for feet and
// hands: what touches the floor, what is the tip.
std::vector<std::vector<int>> subtrees(const BvhMotion& m) {
  std::vector<std::vector<int>> sub(m.joints.size());
  for (int i = static_cast<int>(m.joints.size()) - 1; i >= 0; --i) {
    sub[static_cast<std::size_t>(i)].push_back(i);
    const int par = m.joints[static_cast<std::size_t>(i)].parent;
    if (par >= 0) {
      auto& ps = sub[static_cast<std::size_t>(par)];
      ps.insert(ps.end(), sub[static_cast<std::size_t>(i)].begin(), sub[static_cast<std::size_t>(i)].end());
    }
  }
  return sub;
}

void subtree_points(const BvhMotion& m, const std::vector<int>& sub, const std::vector<dquat>& q,
                    const std::vector<dvec3>& p, std::vector<dvec3>& out) {
  out.clear();
  for (int j : sub) {
    const auto u = static_cast<std::size_t>(j);
    out.push_back(p[u]);
    if (m.joints[u].has_end_site) out.push_back(p[u] + q[u] * dvec3(m.joints[u].end_site));
  }
}

dvec3 snap_axis(dvec3 v) {
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(v[a]) > std::abs(v[best])) best = a;
  dvec3 out(0.0);
  out[best] = v[best] < 0 ? -1 : 1;
  return out;
}

// The rotation taking unit direction a onto unit direction b by the shortest arc.
dquat arc(dvec3 a, dvec3 b) {
  a = glm::normalize(a);
  b = glm::normalize(b);
  const double d = glm::dot(a, b);
  if (d > 1 - 1e-12) return {1, 0, 0, 0};
  if (d < -1 + 1e-12) {
    dvec3 axis = glm::cross(a, dvec3(1, 0, 0));
    if (glm::dot(axis, axis) < 1e-12) axis = glm::cross(a, dvec3(0, 1, 0));
    return glm::angleAxis(std::numbers::pi, glm::normalize(axis));
  }
  const dvec3 c = glm::cross(a, b);
  return glm::normalize(dquat(1 + d, c.x, c.y, c.z));
}

dquat rot_y(double a) { return glm::angleAxis(a, dvec3(0, 1, 0)); }

dquat joint_q(glm::vec3 a) { return dquat(joint_rotation(a)); }

// ---------------------------------------------------------------------------
// The body's side.

float farthest_vertex(const BodyModel& body, int joint, glm::vec3& out) {
  const JointDef& j = body.joints[static_cast<std::size_t>(joint)];
  float best = -1;
  if (j.mesh < 0) return best;
  for (const glm::vec3& v : body.meshes[static_cast<std::size_t>(j.mesh)].positions) {
    const float d = glm::length(v - j.centre);
    if (d > best) best = d, out = v;
  }
  return best;
}

// Counts of joint-frames clamped, in all and per joint.
struct Clamps {
  std::uint32_t* total;
  std::vector<std::uint32_t>* per_joint;
};

glm::vec3 clamp_to(const BodyModel& body, std::size_t joint, glm::vec3 a, const Clamps& clamps) {
  const JointDef& j = body.joints[joint];
  const glm::vec3 c = glm::clamp(a, j.min, j.max);
  if (c == a) return c;
  const double d = std::abs(glm::dot(glm::dquat(joint_rotation(a)), glm::dquat(joint_rotation(c))));
  const double angle = 2 * std::acos(std::min(1.0, d));
  if (angle > kClampCount) {
    ++*clamps.total;
    ++(*clamps.per_joint)[joint];
  }
  return c;
}

glm::vec3 apply(const glm::mat4& m, glm::vec3 p) { return glm::vec3(m * glm::vec4(p, 1.0f)); }

dquat rotation_of(const glm::mat4& m) { return glm::normalize(dquat(glm::quat_cast(glm::mat3(m)))); }

// The analytic leg IK: thigh, shin (knee flexion about x only) and foot so that the
// ankle (the foot joint's centre) reaches `target` and the foot keeps the world
// rotation `foot_world`. `angles` holds the frame's pose and is changed on the
// three joints; `world` is its forward kinematics.
void solve_leg(const BodyModel& body, const GaitLeg& leg, const std::vector<glm::mat4>& world, dvec3 target,
               dquat foot_world, std::vector<glm::vec3>& angles, const Clamps& clamped) {
  const JointDef& thigh = body.joints[leg.thigh];
  const JointDef& shin = body.joints[leg.shin];
  const JointDef& foot = body.joints[leg.foot];
  const dvec3 hip(apply(world[leg.thigh], thigh.centre));
  const dquat parent = rotation_of(world[static_cast<std::size_t>(thigh.parent)]);
  const dquat gt = rotation_of(world[leg.thigh]);
  const dvec3 a = dvec3(shin.centre - thigh.centre), b = dvec3(foot.centre - shin.centre);
  // |a + Rx(θ)·b|² = |a|² + |b|² + 2·(ax·bx + P·cos θ + Q·sin θ).
  const double P = a.y * b.y + a.z * b.z, Q = a.z * b.y - a.y * b.z;
  const double d = glm::length(target - hip);
  const double R = (d * d - glm::dot(a, a) - glm::dot(b, b)) / 2 - a.x * b.x;
  const double K = std::sqrt(P * P + Q * Q);
  const double phi = std::atan2(Q, P);
  const double spread = std::acos(std::clamp(K > 0 ? R / K : 1.0, -1.0, 1.0));
  const double lo = shin.min.x, hi = shin.max.x, now = angles[leg.shin].x;
  double theta = std::clamp(now, lo, hi);
  double best = std::numeric_limits<double>::infinity();
  for (double c :
       {phi + spread, phi - spread, phi + spread - 2 * std::numbers::pi, phi - spread + 2 * std::numbers::pi}) {
    const double k = std::clamp(c, lo, hi);
    const double miss = std::abs(k - c) * 10 + std::abs(k - now);
    if (miss < best) best = miss, theta = k;
  }
  const glm::vec3 knee{static_cast<float>(theta), 0, 0};
  const dvec3 v = a + glm::angleAxis(theta, dvec3(1, 0, 0)) * b;
  // The shortest turn puts the ankle on the target; turning the leg further about
  // the hip-to-target line keeps it there, and may be needed to keep the thigh
  // within its limits (a deep squat twists it past them). Searched in 5° steps for
  // the least miss once clamped, a little weight on the shortest turn.
  const dvec3 line = glm::normalize(target - hip);
  const dquat shortest = arc(gt * v, target - hip) * gt;
  dquat turned = shortest;
  double least = std::numeric_limits<double>::infinity();
  for (int k = -36; k <= 36; ++k) {
    const double psi = k * std::numbers::pi / 36;
    const dquat g = glm::angleAxis(psi, line) * shortest;
    const glm::vec3 a_try = glm::clamp(rotation_angles(glm::quat(glm::inverse(parent) * g), angles[leg.thigh]),
                                       thigh.min, thigh.max);
    const dvec3 ankle = hip + parent * joint_q(a_try) * v;
    const double miss = glm::length(ankle - target) + 0.002 * std::abs(psi);
    if (miss < least) least = miss, turned = g;
  }
  const glm::vec3 ta = clamp_to(body, leg.thigh,
                                rotation_angles(glm::quat(glm::inverse(parent) * turned), angles[leg.thigh]), clamped);
  angles[leg.thigh] = ta;
  angles[leg.shin] = clamp_to(body, leg.shin, knee, clamped);
  const dquat shin_world = parent * joint_q(ta) * joint_q(angles[leg.shin]);
  angles[leg.foot] = clamp_to(body, leg.foot,
                              rotation_angles(glm::quat(glm::inverse(shin_world) * foot_world), angles[leg.foot]),
                              clamped);
}

// Per contact run of one foot: how far its contact point slipped over the floor,
// the largest over the runs. The contact point of a frame is the sole point lowest
// in the capture as copied (`point`, the one the leg IK holds); its horizontal move
// from the frame before is the slip (the same point in both, so a foot rolling over
// its sole or turning on it slips nothing; one dragged along the floor does).
float max_slip(const std::vector<std::vector<glm::vec3>>& sole, const std::vector<std::uint8_t>& contact,
               const std::vector<std::size_t>& point) {
  float worst = 0;
  const std::size_t n = contact.size();
  for (std::size_t a = 0; a < n;) {
    if (!contact[a]) {
      ++a;
      continue;
    }
    std::size_t b = a;
    while (b < n && contact[b]) ++b;
    float slip = 0;
    for (std::size_t f = a + 1; f < b; ++f) {
      const std::size_t k = point[f];
      slip += std::hypot(sole[f][k].x - sole[f - 1][k].x, sole[f][k].z - sole[f - 1][k].z);
    }
    worst = std::max(worst, slip);
    a = b;
  }
  return worst;
}

// A limb (upper arm, forearm, hand; thigh, shin, foot) is solved from the directions
// of the capture's bones rather than by copying their rotations, because the body's
// elbow and knee are hinges and its hand and foot do not twist: a capture's own
// joint axes (CMU's elbows turn about all three) would otherwise be clamped every
// frame. The upper bone points where the capture's does, turned about itself so the
// hinge's axis is the capture's bend axis (u × v; while the limb is nearly straight,
// the axis the upper bone's copied rotation gives); the hinge bends by the capture's
// angle between the bones (less the body's own in its rest pose); the hand or foot
// swings, by the shortest arc, as the capture's tip (finger end, toe end) swings
// relative to the lower bone from the capture's rest pose.
struct Limb {
  std::array<std::size_t, 3> joint{};  // body: upper, lower, end
  std::array<std::size_t, 3> cap{};    // capture joints
  std::size_t tip = 0;                 // capture point of the end's tip: joint, or end site (tip_site)
  bool tip_site = false;
  dvec3 d_u{0.0}, d_v{0.0};  // body rest: the upper and lower bones' directions
  dvec3 a_b{0.0};            // body rest: the hinge's flexing axis
  dvec3 tip_rest{0.0};       // the capture's tip direction at rest, on the body's lower bone (body axes)
  /// A leg: the thigh's twist follows the foot's heading (the body's knee is a
  /// hinge and its foot does not twist, so the toes point where the knee does);
  /// `heading_rest` is the body's toe direction at rest, square to the thigh.
  bool leg = false;
  dvec3 heading_rest{0.0};
};

dvec3 limb_point(const BvhMotion& m, const Limb& lb, const std::vector<dquat>& q, const std::vector<dvec3>& p) {
  const BvhJoint& j = m.joints[lb.tip];
  return lb.tip_site ? p[lb.tip] + q[lb.tip] * dvec3(j.end_site) : p[lb.tip];
}

std::optional<Limb> make_limb(const BodyModel& body, const BvhMotion& m, const std::vector<std::vector<int>>& sub,
                              const std::vector<dquat>& q, const std::vector<dvec3>& p, const dmat3& W, const int b[3],
                              const std::vector<int>& cap, bool leg) {
  Limb lb;
  lb.leg = leg;
  for (int i = 0; i < 3; ++i) {
    lb.joint[static_cast<std::size_t>(i)] = static_cast<std::size_t>(b[i]);
    lb.cap[static_cast<std::size_t>(i)] = static_cast<std::size_t>(cap[static_cast<std::size_t>(b[i])]);
  }
  const JointDef& up = body.joints[lb.joint[0]];
  const JointDef& lo = body.joints[lb.joint[1]];
  const JointDef& en = body.joints[lb.joint[2]];
  lb.d_u = glm::normalize(dvec3(lo.centre - up.centre));
  const dvec3 d_v = glm::normalize(dvec3(en.centre - lo.centre));
  lb.d_v = d_v;
  // The hinge flexes by +rx (a knee) or −rx (an elbow): whichever way its range goes.
  const double sign = lo.max.x >= -lo.min.x ? 1 : -1;
  dvec3 flex = sign * glm::cross(dvec3(1, 0, 0), d_v);
  flex -= glm::dot(flex, lb.d_u) * lb.d_u;
  if (glm::length(flex) < 1e-9) return std::nullopt;
  lb.a_b = glm::normalize(glm::cross(lb.d_u, glm::normalize(flex)));
  // The tip: the joint of the end's subtree farthest from it (the knuckles, the
  // ball of the foot), whose place the end's own rotation alone decides; a finger
  // or toe bending does not move it. The end's End Site when it has no such joint.
  double far = 0;
  for (int j : sub[lb.cap[2]]) {
    const auto u = static_cast<std::size_t>(j);
    const double dj = glm::length(p[u] - p[lb.cap[2]]);
    if (dj > far + 1e-9) far = dj, lb.tip = u, lb.tip_site = false;
  }
  if (far < 1e-9 && m.joints[lb.cap[2]].has_end_site) {
    lb.tip = lb.cap[2];
    lb.tip_site = true;
    far = glm::length(dvec3(m.joints[lb.cap[2]].end_site));
  }
  if (far < 1e-9) return std::nullopt;
  // The tip's rest direction, carried from the capture's rest lower bone onto the
  // axis the body's lower bone hangs along (a T-pose's forearm lies along x, the
  // body's along −y): the end's swing is then measured from there, and a swing
  // square to that axis is one the end's joint makes without twisting (about y).
  const dvec3 v_rest = glm::normalize(W * (p[lb.cap[2]] - p[lb.cap[1]]));
  lb.tip_rest = arc(v_rest, snap_axis(d_v)) * glm::normalize(W * (limb_point(m, lb, q, p) - p[lb.cap[2]]));
  glm::vec3 toe{0.0f};
  if (lb.leg && farthest_vertex(body, static_cast<int>(lb.joint[2]), toe) > 0) {
    dvec3 h = dvec3(toe - en.centre);
    h -= glm::dot(h, lb.d_u) * lb.d_u;
    if (glm::length(h) < 1e-9) return std::nullopt;
    lb.heading_rest = glm::normalize(h);
  } else {
    lb.leg = false;
  }
  if (glm::length(p[lb.cap[1]] - p[lb.cap[0]]) < 1e-9 || glm::length(p[lb.cap[2]] - p[lb.cap[1]]) < 1e-9)
    return std::nullopt;
  return lb;
}

// The frame (x, y, x × y) as a rotation.
dquat frame_of(dvec3 x, dvec3 y) { return glm::normalize(glm::quat_cast(dmat3(x, y, glm::cross(x, y)))); }

void solve_limb(const BodyModel& body, const BvhMotion& m, const Limb& lb, const std::vector<dquat>& q,
                const std::vector<dvec3>& p, const dquat& Wq, const dmat3& W, const std::vector<dquat>& corr,
                std::vector<dquat>& achieved, const std::vector<glm::vec3>& prev, std::vector<glm::vec3>& pose,
                double& swivel, const Clamps& clamps) {
  const std::size_t ju = lb.joint[0], jl = lb.joint[1], je = lb.joint[2];
  const auto par = static_cast<std::size_t>(body.joints[ju].parent);
  const dvec3 u = glm::normalize(W * (p[lb.cap[1]] - p[lb.cap[0]]));
  const dvec3 v = glm::normalize(W * (p[lb.cap[2]] - p[lb.cap[1]]));
  const dvec3 tip = glm::normalize(W * (limb_point(m, lb, q, p) - p[lb.cap[2]]));
  // The hinge's axis where the bend says nothing (the limb nearly straight): for a
  // leg, the one that turns the toes where the capture's point; for an arm, the
  // upper bone's copied rotation's.
  dvec3 a_fb(0.0);
  if (lb.leg) {
    dvec3 h = tip - glm::dot(tip, u) * u;
    if (glm::length(h) > 1e-6)
      a_fb = frame_of(u, glm::normalize(h)) * (glm::inverse(frame_of(lb.d_u, lb.heading_rest)) * lb.a_b);
  }
  if (glm::length(a_fb) < 1e-9) a_fb = (Wq * q[lb.cap[0]] * glm::inverse(Wq) * corr[ju]) * lb.a_b;
  a_fb -= glm::dot(a_fb, u) * u;
  a_fb = glm::length(a_fb) > 1e-9 ? glm::normalize(a_fb) : glm::normalize(glm::cross(u, dvec3(0, 0, 1)));
  const JointDef& lower = body.joints[jl];
  const dvec3 n = glm::cross(u, v);
  const double sn = glm::length(n);
  const double bend = std::atan2(sn, glm::dot(u, v));
  // From 6° to 20° of bend the capture's bones decide the upper bone's turn about
  // itself; below that the straight limb's axis does. A small bend against that
  // axis is the limb a little overstretched: straight, as far as the hinge goes.
  const double t = std::clamp((bend - 0.1) / 0.25, 0.0, 1.0);
  const bool over = sn > 1e-9 && t < 1 && glm::dot(n, a_fb) < 0;
  const double w = over ? 0.0 : t * t * (3 - 2 * t);
  // The hinge angle θ that gives the body's bones the capture's angle between
  // them: d_u·Rx(θ)·d_v = u·v, i.e. A + P·cos θ + Q·sin θ = u·v.
  const dvec3 d = lb.d_u, e = lb.d_v;
  const double A = d.x * e.x, P = d.y * e.y + d.z * e.z, Q = d.z * e.y - d.y * e.z;
  const double K = std::hypot(P, Q), phi = std::atan2(Q, P);
  const double spread = std::acos(std::clamp(K > 0 ? ((over ? 1.0 : glm::dot(u, v)) - A) / K : 1.0, -1.0, 1.0));
  double theta = std::clamp(double(prev[jl].x), double(lower.min.x), double(lower.max.x));
  double best = std::numeric_limits<double>::infinity();
  for (double c : {phi + spread, phi - spread, phi + spread - 2 * std::numbers::pi, phi - spread + 2 * std::numbers::pi,
                   phi + spread + 2 * std::numbers::pi, phi - spread - 2 * std::numbers::pi}) {
    const double k = std::clamp(c, double(lower.min.x), double(lower.max.x));
    const double miss = std::abs(k - c) * 10 + std::abs(k - prev[jl].x);
    if (miss < best) best = miss, theta = k;
  }
  const float flex = static_cast<float>(theta);
  // The upper bone's rotation: onto u, turned so the lower bone lies towards v;
  // for a straight limb, onto u with the hinge's axis on a_fb.
  dquat g_u = frame_of(u, a_fb) * glm::inverse(frame_of(d, lb.a_b));
  if (w > 0) {
    const dvec3 wv = glm::angleAxis(theta, dvec3(1, 0, 0)) * e;
    const dvec3 vp = v - glm::dot(v, u) * u, wp = wv - glm::dot(wv, d) * d;
    if (glm::length(vp) > 1e-9 && glm::length(wp) > 1e-9)
      g_u = glm::slerp(g_u, frame_of(u, glm::normalize(vp)) * glm::inverse(frame_of(d, glm::normalize(wp))), w);
  }
  const JointDef& upper = body.joints[ju];
  const JointDef& end = body.joints[je];
  if (lb.leg && end.max.y <= end.min.y) {
    // The foot cannot twist against the shin, nor the shin against the thigh (a
    // hinge), so a capture's toes turned in or out against its knee (its tibia
    // rotating) would be clamped at the foot. The whole leg swivels instead, about
    // the line from the hip to the ankle (the ankle stays), until the foot's twist
    // is within its limits: the toes point where the capture's do, the knee a few
    // degrees off where the capture's points.
    const dvec3 a = dvec3(lower.centre - upper.centre), b = dvec3(end.centre - lower.centre);
    // The foot's twist beyond its limits for the thigh's rotation g; `line` is set
    // to the hip-to-ankle direction under it.
    auto excess_for = [&](const dquat& g, dvec3& line) {
      const dquat au = achieved[par] *
                       joint_q(glm::clamp(rotation_angles(glm::quat(glm::inverse(achieved[par]) * g), prev[ju]),
                                          upper.min, upper.max));
      const dquat al = au * joint_q(glm::clamp(glm::vec3(flex, 0, 0), lower.min, lower.max));
      const glm::vec3 want = rotation_angles(glm::quat(arc(lb.tip_rest, glm::inverse(al) * tip)), prev[je]);
      line = glm::normalize(au * (a + glm::angleAxis(double(flex), dvec3(1, 0, 0)) * b));
      return want.y - std::clamp(want.y, end.min.y, end.max.y);
    };
    // Searched near the last frame's swivel (so it never jumps: at most 3 rad/s,
    // and ±0.6 rad in all) for the least twist left over; a little weight on
    // staying put breaks ties.
    const dquat base = g_u;
    const double start = swivel, reach = 3.0 * m.frame_time;
    dvec3 line(0.0), unused(0.0);
    (void)excess_for(base, line);
    double best = std::numeric_limits<double>::infinity();
    for (int k = -8; k <= 8; ++k) {
      const double c = std::clamp(start + reach * k / 8, -0.6, 0.6);
      const dquat tried = glm::normalize(glm::angleAxis(c, line) * base);
      const double score = std::abs(excess_for(tried, unused)) + 0.2 * std::abs(c - start);
      if (score < best) best = score, g_u = tried, swivel = c;
    }
  }
  pose[ju] = clamp_to(body, ju, rotation_angles(glm::quat(glm::inverse(achieved[par]) * g_u), prev[ju]), clamps);
  achieved[ju] = achieved[par] * joint_q(pose[ju]);
  glm::vec3 lower_angles(flex, 0, 0);
  if (!lb.leg && lower.max.y > lower.min.y) {
    // The forearm's twist (pronation) turns the hand's bend into the wrist's
    // flexion plane (about z), where the wrist bends farthest. The bend is the
    // capture's own (its tip off its forearm), not what the body's elbow could not
    // follow; while the hand is nearly straight the twist stays as it was.
    const dquat al = achieved[ju] * joint_q(glm::clamp(lower_angles, lower.min, lower.max));
    const dvec3 bent = tip - glm::dot(tip, v) * v;
    const double off = glm::length(bent);
    const dvec3 d_v = glm::normalize(dvec3(end.centre - lower.centre));
    dvec3 dfl = glm::inverse(al) * bent;
    dfl -= glm::dot(dfl, d_v) * d_v;
    const dvec3 plane = glm::normalize(glm::cross(dvec3(0, 0, 1), d_v));
    double psi = std::atan2(glm::dot(glm::cross(plane, dfl), d_v), glm::dot(plane, dfl));
    if (psi > std::numbers::pi / 2) psi -= std::numbers::pi;
    if (psi < -std::numbers::pi / 2) psi += std::numbers::pi;
    const double t = std::clamp((off - 0.09) / 0.17, 0.0, 1.0);
    const double w = t * t * (3 - 2 * t);
    // The twist about the forearm's own axis: the joint's y (the forearm hangs along −y).
    lower_angles.y = static_cast<float>(prev[jl].y + w * (psi * (d_v.y < 0 ? -1 : 1) - prev[jl].y));
  }
  pose[jl] = clamp_to(body, jl, lower_angles, clamps);
  achieved[jl] = achieved[ju] * joint_q(pose[jl]);
  const dquat swing = arc(lb.tip_rest, glm::inverse(achieved[jl]) * tip);
  pose[je] = clamp_to(body, je, rotation_angles(glm::quat(swing), prev[je]), clamps);
  achieved[je] = achieved[jl] * joint_q(pose[je]);
}

}  // namespace

std::vector<JointMapEntry> guess_joint_map(const BvhMotion& capture, const BodyModel& body, std::string* convention) {
  if (capture.joints.empty()) throw std::invalid_argument("guess_joint_map: the capture has no joints");
  if (body.joints.empty()) throw std::invalid_argument("guess_joint_map: body '" + body.name + "' has no joints");
  const NameIndex idx = index_names(capture);
  for (const Convention& cv : kConventions) {
    // The legs and arms must all be there, on both sides.
    bool all = true;
    for (std::size_t l = 1; l < kBodyLimbs.size() && all; ++l)
      for (const char* side : {cv.left, cv.right})
        if (find_any(idx, side, cv.limbs[l]) < 0) all = false;
    if (!all) continue;
    std::vector<JointMapEntry> map;
    std::vector<int> used;
    auto add = [&](const std::string& body_joint, int cap) {
      if (cap < 0 || body.find_joint(body_joint) < 0) return;
      if (std::find(used.begin(), used.end(), cap) != used.end()) return;
      used.push_back(cap);
      map.push_back({body_joint, capture.joints[static_cast<std::size_t>(cap)].name});
    };
    add(body.joints[0].name, 0);
    const int neck = find_any(idx, "", cv.neck);
    if (cv.spine_by_name) {
      add("Abdomen", find_any(idx, "", "abdomen"));
      add("Chest", find_any(idx, "", "chest"));
    } else if (neck > 0 && body.find_joint("Neck") >= 0 && body.find_joint("Hip") >= 0) {
      // The capture joints between the root and the neck, root side first.
      std::vector<int> chain;
      for (int j = capture.joints[static_cast<std::size_t>(neck)].parent; j > 0;
           j = capture.joints[static_cast<std::size_t>(j)].parent)
        chain.insert(chain.begin(), j);
      std::vector<dquat> q;
      std::vector<dvec3> p;
      capture_pose(capture, -1, q, p);
      const dvec3 up = snap_axis(p[static_cast<std::size_t>(neck)] - p[0]);
      const double span = glm::dot(p[static_cast<std::size_t>(neck)] - p[0], up);
      const float hip_y = body.joints[static_cast<std::size_t>(body.find_joint("Hip"))].centre.y;
      const float neck_y = body.joints[static_cast<std::size_t>(body.find_joint("Neck"))].centre.y;
      // The chest is where the collars hang from, when they hang from the chain;
      // the abdomen the chain joint below it nearest the body's abdomen in height.
      auto height = [&](std::size_t i) { return glm::dot(p[static_cast<std::size_t>(chain[i])] - p[0], up) / span; };
      auto want = [&](const char* name) {
        const int bj = body.find_joint(name);
        return bj < 0 ? -1.0 : (body.joints[static_cast<std::size_t>(bj)].centre.y - hip_y) / (neck_y - hip_y);
      };
      std::size_t chest = chain.size();
      const int collar = find_any(idx, cv.left, cv.limbs[0]);
      if (collar >= 0)
        for (std::size_t i = 0; i < chain.size(); ++i)
          if (chain[i] == capture.joints[static_cast<std::size_t>(collar)].parent) chest = i;
      if (chest == chain.size() && !chain.empty() && span > 0) {
        chest = 0;
        for (std::size_t i = 1; i < chain.size(); ++i)
          if (std::abs(height(i) - want("Chest")) < std::abs(height(chest) - want("Chest"))) chest = i;
      }
      if (chest < chain.size() && span > 0) {
        if (chest > 0) {
          std::size_t abdomen = 0;
          for (std::size_t i = 1; i < chest; ++i)
            if (std::abs(height(i) - want("Abdomen")) < std::abs(height(abdomen) - want("Abdomen"))) abdomen = i;
          add("Abdomen", chain[abdomen]);
        }
        add("Chest", chain[chest]);
      }
    }
    add("Neck", neck);
    add("Head", find_any(idx, "", cv.head));
    for (std::size_t l = 0; l < kBodyLimbs.size(); ++l) {
      add(std::string("Left_") + kBodyLimbs[l], find_any(idx, cv.left, cv.limbs[l]));
      add(std::string("Right_") + kBodyLimbs[l], find_any(idx, cv.right, cv.limbs[l]));
    }
    if (convention) *convention = cv.name;
    return map;
  }
  throw std::invalid_argument(
      "guess_joint_map: no naming convention finds both legs and arms among the capture's " +
      std::to_string(capture.joints.size()) +
      " joints (looked for simhuman's Left_Thigh/Left_Shin/..., Mixamo's LeftUpLeg/LeftLeg/LeftArm/..., CMU's "
      "LeftHip/LeftKnee/LeftShoulder/LeftElbow/... and H-Anim's l_hip/l_knee/l_shoulder/l_elbow/...); a skeleton "
      "with other names needs a joint map file (docs/mocap.md)");
}

RetargetedClip retarget(const BvhMotion& m, const BodyModel& body, const GaitAsset& gait, const RetargetOptions& opt) {
  if (m.frames == 0 || m.joints.empty())
    throw std::invalid_argument("retarget: the capture has no frames (expected at least one)");
  if (!(m.frame_time > 0)) throw std::invalid_argument("retarget: the capture's frame time must be > 0");
  if (gait.joint_count != body.joints.size())
    throw std::invalid_argument("retarget: the walk asset is not for body '" + body.name + "'");
  for (float f : {opt.contact_height, opt.contact_speed, opt.ik_fade, opt.blend_in, opt.blend_out})
    if (!std::isfinite(f) || f < 0) throw std::invalid_argument("retarget: options must be finite and >= 0");

  RetargetedClip out;
  RetargetReport& rep = out.report;
  std::vector<JointMapEntry> map = opt.map;
  if (map.empty()) {
    map = guess_joint_map(m, body, &rep.convention);
  } else {
    rep.convention = "file";
  }
  const std::size_t nj = body.joints.size();
  std::vector<int> cap(nj, -1);  // body joint -> capture joint
  for (const JointMapEntry& e : map) {
    const int bj = body.find_joint(e.body);
    if (bj < 0)
      throw std::invalid_argument("retarget: the map names body joint '" + e.body + "', which body '" + body.name +
                                  "' does not have");
    if (e.capture.empty()) continue;
    const int cj = m.find_joint(e.capture);
    if (cj < 0)
      throw std::invalid_argument("retarget: the map names capture joint '" + e.capture +
                                  "', which the capture does not have");
    cap[static_cast<std::size_t>(bj)] = cj;
  }
  if (cap[0] < 0) cap[0] = 0;
  if (cap[0] != 0)
    throw std::invalid_argument("retarget: the body's root '" + body.joints[0].name +
                                "' must take the capture's root '" + m.joints[0].name + "'");
  const GaitLeg* legs[2] = {&gait.legs[0], &gait.legs[1]};
  for (const GaitLeg* leg : legs)
    for (std::uint16_t j : {leg->thigh, leg->foot})
      if (cap[j] < 0)
        throw std::invalid_argument("retarget: body joint '" + body.joints[j].name +
                                    "' has no capture joint (the legs and feet must be mapped)");

  rep.clamped_per_joint.assign(nj, 0);
  const Clamps clamps{&rep.clamped_joint_frames, &rep.clamped_per_joint};
  rep.frames = m.frames;
  rep.fps = 1 / m.frame_time;
  rep.joints_in_file = static_cast<std::uint32_t>(m.joints.size());
  {
    std::vector<std::uint8_t> taken(m.joints.size(), 0);
    for (std::size_t j = 0; j < nj; ++j) {
      if (cap[j] >= 0) {
        taken[static_cast<std::size_t>(cap[j])] = 1;
        ++rep.joints_mapped;
      } else {
        rep.unmatched.push_back(body.joints[j].name);
      }
    }
    for (std::size_t i = 0; i < m.joints.size(); ++i)
      if (!taken[i]) rep.unmapped.push_back(m.joints[i].name);
  }

  // The capture's axes and scale, from its rest pose.
  const auto sub = subtrees(m);
  std::vector<dquat> q;
  std::vector<dvec3> p;
  std::vector<dvec3> pts;
  capture_pose(m, -1, q, p);
  const auto cfoot = [&](int side) { return static_cast<std::size_t>(cap[legs[side]->foot]); };
  const auto cthigh = [&](int side) { return static_cast<std::size_t>(cap[legs[side]->thigh]); };
  const int head_b = body.find_joint("Head");
  const dvec3 top = head_b >= 0 && cap[static_cast<std::size_t>(head_b)] >= 0
                        ? p[static_cast<std::size_t>(cap[static_cast<std::size_t>(head_b)])]
                        : p[0];
  const dvec3 up = snap_axis(top - (p[cfoot(0)] + p[cfoot(1)]) / 2.0);
  dvec3 left = p[cthigh(0)] - p[cthigh(1)];
  left -= glm::dot(left, up) * up;
  if (glm::dot(left, left) < 1e-12)
    throw std::invalid_argument("retarget: the capture's thighs do not lie side by side in its rest pose");
  left = snap_axis(left);
  const dvec3 fwd = glm::cross(left, up);
  const dmat3 W = glm::transpose(dmat3(left, up, fwd));  // capture axes -> body axes
  const dquat Wq = glm::quat_cast(W);
  subtree_points(m, sub[cfoot(0)], q, p, pts);
  double low = std::numeric_limits<double>::infinity();
  for (const dvec3& v : pts) low = std::min(low, glm::dot(v, up));
  // The legs' length: thigh and shin bones end to end, then the ankle's height
  // over the sole, so a rest pose with the legs apart (CMU's, 20° out) measures its
  // legs as long as they are when they stand straight.
  const int cknee = cap[legs[0]->shin];
  const JointDef& bt = body.joints[legs[0]->thigh];
  const JointDef& bs = body.joints[legs[0]->shin];
  const JointDef& bf = body.joints[legs[0]->foot];
  const double body_leg = glm::length(bs.centre - bt.centre) + glm::length(bf.centre - bs.centre) +
                          (bf.centre.y - (bt.centre.y - gait.leg_length));
  const double capture_leg = cknee >= 0 ? glm::length(p[static_cast<std::size_t>(cknee)] - p[cthigh(0)]) +
                                              glm::length(p[cfoot(0)] - p[static_cast<std::size_t>(cknee)]) +
                                              glm::dot(p[cfoot(0)], up) - low
                                        : glm::dot(p[cthigh(0)], up) - low;
  if (!(capture_leg > 0))
    throw std::invalid_argument("retarget: the capture's left leg has no length in its rest pose");
  const double s = body_leg / capture_leg;
  rep.scale = static_cast<float>(s);

  // The rest-pose corrections of the limbs.
  std::vector<dquat> corr(nj, dquat(1, 0, 0, 0));
  for (const char* side : {"Left_", "Right_"})
    for (const char* limb : {"Shoulder", "Forearm", "Hand", "Thigh", "Shin"}) {
      const int bj = body.find_joint(std::string(side) + limb);
      if (bj < 0 || cap[static_cast<std::size_t>(bj)] < 0) continue;
      const auto cj = static_cast<std::size_t>(cap[static_cast<std::size_t>(bj)]);
      glm::vec3 body_end{0.0f};
      dvec3 cap_dir(0.0);
      bool have = false;
      for (std::size_t c = 0; c < nj && !have; ++c)
        if (body.joints[c].parent == bj && cap[c] >= 0) {
          body_end = body.joints[c].centre;
          cap_dir = p[static_cast<std::size_t>(cap[c])] - p[cj];
          have = true;
        }
      if (!have) {
        if (farthest_vertex(body, bj, body_end) < 0) continue;
        subtree_points(m, sub[cj], q, p, pts);
        double far = 0;
        for (const dvec3& v : pts)
          if (glm::length(v - p[cj]) > far) far = glm::length(v - p[cj]), cap_dir = v - p[cj];
      }
      const dvec3 body_dir = dvec3(body_end - body.joints[static_cast<std::size_t>(bj)].centre);
      if (glm::length(cap_dir) < 1e-9 || glm::length(body_dir) < 1e-9) continue;
      corr[static_cast<std::size_t>(bj)] = arc(body_dir, W * cap_dir);
    }

  // The capture's floor: where its lowest foot point is in the frames it is lowest
  // (the 10th percentile of each frame's lowest). Not the lowest it ever comes: a
  // foot marker that dips through the floor in a few frames would lift the whole
  // capture; and most frames have a foot down.
  std::vector<double> lowest(m.frames, std::numeric_limits<double>::infinity());
  for (long f = 0; f < static_cast<long>(m.frames); ++f) {
    capture_pose(m, f, q, p);
    for (int side = 0; side < 2; ++side) {
      subtree_points(m, sub[cfoot(side)], q, p, pts);
      for (const dvec3& v : pts)
        lowest[static_cast<std::size_t>(f)] = std::min(lowest[static_cast<std::size_t>(f)], glm::dot(v, up));
    }
  }
  std::vector<double> sorted = lowest;
  const auto tenth = sorted.begin() + static_cast<long>(sorted.size() / 10);
  std::nth_element(sorted.begin(), tenth, sorted.end());
  const double floor = *tenth;

  // The limbs, solved by their bones' directions (see Limb), from the rest pose.
  capture_pose(m, -1, q, p);
  std::vector<Limb> limbs;
  std::vector<std::int8_t> in_limb(nj, -1);  // which limb a body joint belongs to
  for (const char* side : {"Left_", "Right_"})
    for (const auto& names : {std::array<const char*, 3>{"Shoulder", "Forearm", "Hand"},
                              std::array<const char*, 3>{"Thigh", "Shin", "Foot"}}) {
      int b[3];
      bool ok = true;
      for (int i = 0; i < 3; ++i) {
        b[i] = body.find_joint(std::string(side) + names[static_cast<std::size_t>(i)]);
        ok = ok && b[i] >= 0 && cap[static_cast<std::size_t>(b[i])] >= 0;
      }
      if (!ok || body.joints[static_cast<std::size_t>(b[1])].parent != b[0] ||
          body.joints[static_cast<std::size_t>(b[2])].parent != b[1])
        continue;
      if (const auto limb = make_limb(body, m, sub, q, p, W, b, cap, names[0] == std::string("Thigh"))) {
        for (int i = 0; i < 3; ++i) in_limb[static_cast<std::size_t>(b[i])] = static_cast<std::int8_t>(limbs.size());
        limbs.push_back(*limb);
      }
    }

  std::vector<double> swivels(limbs.size(), 0.0);  // each leg's swivel at the last frame

  // Every frame: the pose copied, clamped, with its root.
  const glm::vec3 hip_c = body.joints[0].centre;
  const glm::vec3 mid_body = (body.joints[legs[0]->thigh].centre + body.joints[legs[1]->thigh].centre) / 2.0f;
  std::vector<glm::vec3> prev(nj, glm::vec3(0.0f));
  std::vector<dquat> achieved(nj);
  out.poses.resize(m.frames);
  out.root.resize(m.frames);
  std::vector<std::array<std::vector<glm::vec3>, 2>> foot_low(m.frames);  // capture foot points, body metres
  double heading_prev = 0;
  glm::dvec2 mid_prev(0.0);
  for (long f = 0; f < static_cast<long>(m.frames); ++f) {
    capture_pose(m, f, q, p);
    std::vector<glm::vec3>& pose = out.poses[static_cast<std::size_t>(f)];
    pose.assign(nj, glm::vec3(0.0f));
    const dquat g_hip = Wq * q[0] * glm::inverse(Wq);
    const dvec3 l = g_hip * dvec3(1, 0, 0);
    double h = std::atan2(-l.z, l.x);
    h += 2 * std::numbers::pi * std::round((heading_prev - h) / (2 * std::numbers::pi));
    heading_prev = h;
    const dquat yaw = rot_y(h);
    pose[0] = clamp_to(body, 0, rotation_angles(glm::quat(glm::inverse(yaw) * g_hip), prev[0]), clamps);
    achieved[0] = yaw * joint_q(pose[0]);
    for (std::size_t j = 1; j < nj; ++j) {
      const auto par = static_cast<std::size_t>(body.joints[j].parent);
      if (in_limb[j] >= 0) {
        const Limb& lb = limbs[static_cast<std::size_t>(in_limb[j])];
        if (j == lb.joint[0])
          solve_limb(body, m, lb, q, p, Wq, W, corr, achieved, prev, pose,
                     swivels[static_cast<std::size_t>(in_limb[j])], clamps);
        continue;
      }
      if (cap[j] >= 0) {
        const dquat g = Wq * q[static_cast<std::size_t>(cap[j])] * glm::inverse(Wq) * corr[j];
        pose[j] = clamp_to(body, j, rotation_angles(glm::quat(glm::inverse(achieved[par]) * g), prev[j]), clamps);
      } else {
        pose[j] = clamp_to(body, j, glm::vec3(0.0f), clamps);
      }
      achieved[j] = achieved[par] * joint_q(pose[j]);
    }
    prev = pose;
    // The thighs' midpoint, on the body's scale over the capture's floor.
    const dvec3 mid_cap = (p[cthigh(0)] + p[cthigh(1)]) / 2.0;
    dvec3 target = s * (W * mid_cap);
    target.y = s * (glm::dot(mid_cap, up) - floor);
    const dvec3 hip_to_mid = yaw * (dvec3(hip_c) + joint_q(pose[0]) * dvec3(mid_body - hip_c));
    RootKey& rk = out.root[static_cast<std::size_t>(f)];
    rk.translation = glm::vec3(target - hip_to_mid);
    rk.heading = static_cast<float>(h);
    const glm::dvec2 mid_xz(target.x, target.z);
    if (f > 0) rep.root_distance_m += static_cast<float>(glm::length(mid_xz - mid_prev));
    mid_prev = mid_xz;
    for (int side = 0; side < 2; ++side) {
      subtree_points(m, sub[cfoot(side)], q, p, pts);
      for (const dvec3& v : pts) {
        dvec3 b = s * (W * v);
        b.y = s * (glm::dot(v, up) - floor);
        foot_low[static_cast<std::size_t>(f)][static_cast<std::size_t>(side)].push_back(glm::vec3(b));
      }
    }
  }

  // Contacts: the capture's foot near its floor and slow.
  const std::size_t nf = m.frames;
  for (int side = 0; side < 2; ++side) {
    auto& c = out.contact[side];
    c.assign(nf, 0);
    for (std::size_t f = 0; f < nf; ++f) {
      const auto& now = foot_low[f][static_cast<std::size_t>(side)];
      std::size_t k = 0;
      for (std::size_t i = 1; i < now.size(); ++i)
        if (now[i].y < now[k].y) k = i;
      const auto& a = foot_low[f > 0 ? f - 1 : f][static_cast<std::size_t>(side)];
      const auto& b = foot_low[f + 1 < nf ? f + 1 : f][static_cast<std::size_t>(side)];
      const double span = (f + 1 < nf ? 1 : 0) + (f > 0 ? 1 : 0);
      const double speed = span > 0 ? std::hypot(b[k].x - a[k].x, b[k].z - a[k].z) / (span * m.frame_time) : 0.0;
      c[f] = now[k].y < opt.contact_height && speed < opt.contact_speed ? 1 : 0;
    }
    // Gaps of a frame or two are noise; so are contacts of a frame or two.
    for (std::size_t f = 1; f + 2 < nf; ++f)
      if (c[f - 1] && !c[f] && (c[f + 1] || c[f + 2])) c[f] = 1;
    for (std::size_t a = 0; a < nf;) {
      if (!c[a]) {
        ++a;
        continue;
      }
      std::size_t b = a;
      while (b < nf && c[b]) ++b;
      if (b - a < 3) std::fill(c.begin() + static_cast<long>(a), c.begin() + static_cast<long>(b), 0);
      a = b;
    }
    rep.contact_frames[side] = static_cast<std::uint32_t>(std::count(c.begin(), c.end(), 1));
  }

  // The feet: measured before, then held by the leg IK, then measured again.
  const auto layout = make_skeleton_layout(body);
  SkeletonPose sp;
  sp.world.resize(nj);
  auto fk = [&](std::size_t f) {
    sp.angles = out.poses[f];
    compute_pose(*layout, sp, root_matrix(RootTransform{out.root[f].translation, out.root[f].heading}));
  };
  auto sole_points = [&](const GaitLeg& leg, std::vector<glm::vec3>& to) {
    const glm::mat4& w = sp.world[leg.foot];
    to.clear();
    for (const glm::vec3& v : leg.sole) to.push_back(apply(w, v));
  };
  std::array<std::vector<std::vector<glm::vec3>>, 2> points;
  for (int side = 0; side < 2; ++side) points[static_cast<std::size_t>(side)].resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    fk(f);
    for (int side = 0; side < 2; ++side) sole_points(*legs[side], points[static_cast<std::size_t>(side)][f]);
  }
  // Each frame's contact point, in the capture as copied.
  std::array<std::vector<std::size_t>, 2> contact_point;
  for (std::size_t side = 0; side < 2; ++side) {
    contact_point[side].resize(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      const auto& pts_f = points[side][f];
      std::size_t k = 0;
      for (std::size_t i = 1; i < pts_f.size(); ++i)
        if (pts_f[i].y < pts_f[k].y) k = i;
      contact_point[side][f] = k;
    }
  }
  for (int side = 0; side < 2; ++side)
    rep.max_foot_skate_before_ik_m = std::max(rep.max_foot_skate_before_ik_m,
                                              max_slip(points[static_cast<std::size_t>(side)], out.contact[side],
                                                       contact_point[static_cast<std::size_t>(side)]));

  if (opt.fix_feet) {
    const long fade = std::max(1L, std::lround(opt.ik_fade / m.frame_time));
    // The most a leg reaches from hip to ankle (thigh and shin end to end, a hair short).
    const double reach = 0.995 *
                         (glm::length(dvec3(bs.centre - bt.centre)) + glm::length(dvec3(bf.centre - bs.centre)));
    const std::vector<std::vector<glm::vec3>> copied = out.poses;
    // One pass of the leg IK over every frame; `need` collects how far the hips
    // would have to come down, per frame, for a held foot out of reach.
    auto ik_pass = [&](const Clamps& cl, std::vector<double>& need) {
      for (int side = 0; side < 2; ++side) {
        const GaitLeg& leg = *legs[side];
        const auto& c = out.contact[side];
        const JointDef& fj = body.joints[leg.foot];
        // Each frame's weight and the contact run it belongs to (nearest).
        std::vector<double> weight(nf, 0);
        std::vector<long> run_of(nf, -1);
        std::vector<std::size_t> run_start;
        for (std::size_t a = 0; a < nf;) {
          if (!c[a]) {
            ++a;
            continue;
          }
          std::size_t b = a;
          while (b < nf && c[b]) ++b;
          const long r = static_cast<long>(run_start.size());
          run_start.push_back(a);
          for (long f = static_cast<long>(a) - fade; f < static_cast<long>(b) + fade; ++f) {
            if (f < 0 || f >= static_cast<long>(nf)) continue;
            const double w = f < static_cast<long>(a)    ? double(f - (static_cast<long>(a) - fade)) / double(fade)
                             : f >= static_cast<long>(b) ? double(static_cast<long>(b) + fade - f) / double(fade)
                                                         : 1.0;
            if (w > weight[static_cast<std::size_t>(f)])
              weight[static_cast<std::size_t>(f)] = w, run_of[static_cast<std::size_t>(f)] = r;
          }
          a = b;
        }
        // Where each run holds its sole point: the lowest one where it begins, on the floor.
        std::vector<glm::dvec3> hold(run_start.size());
        std::vector<int> held(run_start.size(), 0);
        for (std::size_t r = 0; r < run_start.size(); ++r) {
          fk(run_start[r]);
          const std::vector<glm::vec3>& sole = leg.sole;
          int k = 0;
          for (std::size_t i = 1; i < sole.size(); ++i)
            if (apply(sp.world[leg.foot], sole[i]).y < apply(sp.world[leg.foot], sole[static_cast<std::size_t>(k)]).y)
              k = static_cast<int>(i);
          held[r] = k;
          hold[r] = glm::dvec3(apply(sp.world[leg.foot], sole[static_cast<std::size_t>(k)]));
          hold[r].y = 0;
        }
        glm::mat4 last_foot(1.0f);
        long last_run = -1;
        for (std::size_t f = 0; f < nf; ++f) {
          fk(f);
          const glm::mat4 wf = sp.world[leg.foot];
          const dquat gf = rotation_of(wf);
          const dvec3 ankle(apply(wf, fj.centre));
          dvec3 want = ankle;
          const long r = run_of[f];
          if (r >= 0) {
            const auto ru = static_cast<std::size_t>(r);
            if (c[f]) {
              // Rolling onto another sole point: hold that one from where it is now.
              int k = 0;
              for (std::size_t i = 1; i < leg.sole.size(); ++i)
                if (apply(wf, leg.sole[i]).y < apply(wf, leg.sole[static_cast<std::size_t>(k)]).y)
                  k = static_cast<int>(i);
              if (k != held[ru] && last_run == r) {
                held[ru] = k;
                hold[ru] = glm::dvec3(apply(last_foot, leg.sole[static_cast<std::size_t>(k)]));
                hold[ru].y = 0;
              }
            }
            const dvec3 pinned = hold[ru] - gf * dvec3(leg.sole[static_cast<std::size_t>(held[ru])] - fj.centre);
            want = ankle + weight[f] * (pinned - ankle);
          }
          // No sole point under the floor.
          double lowest = std::numeric_limits<double>::infinity();
          for (const glm::vec3& sp_pt : leg.sole) lowest = std::min(lowest, want.y + (gf * dvec3(sp_pt - fj.centre)).y);
          if (lowest < 0) want.y -= lowest;
          if (glm::length(want - ankle) > 1e-6) {
            // How far the hips would have to come down for the leg to reach.
            const dvec3 hipw(apply(sp.world[leg.thigh], body.joints[leg.thigh].centre));
            const double horiz = std::hypot(want.x - hipw.x, want.z - hipw.z);
            if (horiz < reach) {
              const double drop = (hipw.y - want.y) - std::sqrt(reach * reach - horiz * horiz);
              if (drop > 0) need[f] = std::max(need[f], drop * weight[f]);
            }
            solve_leg(body, leg, sp.world, want, gf, out.poses[f], cl);
            fk(f);
          }
          last_foot = sp.world[leg.foot];
          last_run = c[f] ? r : -1;
        }
      }
    };
    // A capture whose legs are relatively longer than the body's, or whose feet
    // stay put while the hips move on, holds feet the body cannot reach: the hips
    // come down by what the legs lack (the largest need within a fade either side,
    // then averaged over it, so they sink and rise smoothly), and the legs are
    // solved again from the copied pose.
    std::vector<double> need(nf, 0.0);
    std::uint32_t scratch_total = 0;
    std::vector<std::uint32_t> scratch_per(nj, 0);
    ik_pass(Clamps{&scratch_total, &scratch_per}, need);
    if (*std::max_element(need.begin(), need.end()) > 1e-3) {
      std::vector<double> widest(nf, 0.0), drop(nf, 0.0);
      for (std::size_t f = 0; f < nf; ++f)
        for (long g = static_cast<long>(f) - fade; g <= static_cast<long>(f) + fade; ++g)
          if (g >= 0 && g < static_cast<long>(nf)) widest[f] = std::max(widest[f], need[static_cast<std::size_t>(g)]);
      for (std::size_t f = 0; f < nf; ++f) {
        double sum = 0;
        int n = 0;
        for (long g = static_cast<long>(f) - fade; g <= static_cast<long>(f) + fade; ++g)
          if (g >= 0 && g < static_cast<long>(nf)) sum += widest[static_cast<std::size_t>(g)], ++n;
        drop[f] = sum / n;
        out.root[f].translation.y -= static_cast<float>(drop[f]);
        rep.max_hip_drop_m = std::max(rep.max_hip_drop_m, static_cast<float>(drop[f]));
      }
      out.poses = copied;
    }
    std::fill(need.begin(), need.end(), 0.0);
    ik_pass(clamps, need);
    for (std::size_t f = 0; f < nf; ++f) {
      fk(f);
      for (int side = 0; side < 2; ++side) sole_points(*legs[side], points[static_cast<std::size_t>(side)][f]);
    }
  }
  for (int side = 0; side < 2; ++side)
    rep.max_foot_skate_m = std::max(rep.max_foot_skate_m,
                                    max_slip(points[static_cast<std::size_t>(side)], out.contact[side],
                                             contact_point[static_cast<std::size_t>(side)]));

  // The clip: one key per frame, the first reached over the blend.
  auto clip = std::make_shared<KeyframeClip>();
  clip->name = "mocap";
  clip->keys.reserve(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    auto key = std::make_shared<PoseKey>();
    key->name = "frame " + std::to_string(f + 1);
    key->angles = out.poses[f];
    key->mask.assign(nj, 1);
    clip->keys.push_back({std::move(key), f == 0 ? opt.blend_in : static_cast<float>(m.frame_time),
                          f == 0 ? Easing::ease_in_out : Easing::linear});
  }
  clip->root = out.root;
  if (opt.blend_out > 0 && gait.rest) {
    // Standing in the walk's rest pose with the thighs' midpoint over the last
    // frame's, on the floor, facing as the capture ended.
    const RootKey& last = out.root.back();
    SkeletonPose end;
    end.world.resize(nj);
    end.angles = out.poses.back();
    compute_pose(*layout, end, root_matrix(RootTransform{last.translation, last.heading}));
    const glm::vec3 mid_end = (apply(end.world[legs[0]->thigh], body.joints[legs[0]->thigh].centre) +
                               apply(end.world[legs[1]->thigh], body.joints[legs[1]->thigh].centre)) /
                              2.0f;
    const glm::vec3 under = glm::vec3(rot_y(last.heading) * dvec3(mid_body));
    auto key = std::make_shared<PoseKey>();
    key->name = "stand";
    key->angles = gait.rest->angles;
    key->mask.assign(nj, 1);
    clip->keys.push_back({std::move(key), opt.blend_out, Easing::ease_in_out});
    clip->root.push_back({{mid_end.x - under.x, 0.0f, mid_end.z - under.z}, last.heading});
  }
  out.clip = std::move(clip);
  return out;
}

BvhMotion to_bvh(const BodyModel& body, const std::vector<std::vector<glm::vec3>>& poses,
                 const std::vector<RootKey>& root, double frame_time) {
  if (body.joints.empty()) throw std::invalid_argument("to_bvh: body '" + body.name + "' has no joints");
  if (poses.size() != root.size()) throw std::invalid_argument("to_bvh: expected one root per pose");
  const std::size_t nj = body.joints.size();
  constexpr float cm = 100;
  BvhMotion m;
  m.frame_time = frame_time;
  m.frames = static_cast<std::uint32_t>(poses.size());
  // The body's joints are parents first; BVH needs them depth first, which the
  // shipped bodies are (checked: the writer refuses any other order).
  for (std::size_t j = 0; j < nj; ++j) {
    const JointDef& d = body.joints[j];
    BvhJoint b;
    b.name = d.name;
    b.parent = d.parent;
    b.offset = d.parent < 0 ? glm::vec3(0.0f)
                            : (d.centre - body.joints[static_cast<std::size_t>(d.parent)].centre) * cm;
    if (j == 0) b.channels = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position};
    b.channels.insert(b.channels.end(), {BvhChannel::x_rotation, BvhChannel::y_rotation, BvhChannel::z_rotation});
    b.first_channel = m.channels;
    m.channels += static_cast<std::uint32_t>(b.channels.size());
    bool leaf = true;
    for (const JointDef& c : body.joints)
      if (c.parent == static_cast<int>(j)) leaf = false;
    if (leaf) {
      glm::vec3 tip{0.0f};
      const JointDef& jd = body.joints[j];
      if (jd.mesh >= 0 && body.meshes[static_cast<std::size_t>(jd.mesh)].positions.size() > 0) {
        // A foot's tip is the foremost of its lowest points, so the legs measure the
        // same in the file as on the body; any other leaf's is its farthest point.
        const auto& pos = body.meshes[static_cast<std::size_t>(jd.mesh)].positions;
        float lo = std::numeric_limits<float>::infinity();
        for (const glm::vec3& v : pos) lo = std::min(lo, v.y);
        const bool foot = lo < 0.005f;
        float best = -std::numeric_limits<float>::infinity();
        for (const glm::vec3& v : pos) {
          const float score = foot ? (v.y <= lo ? v.z : -std::numeric_limits<float>::infinity())
                                   : glm::length(v - jd.centre);
          if (score > best) best = score, tip = v;
        }
        b.has_end_site = true;
        b.end_site = (tip - jd.centre) * cm;
      }
    }
    m.joints.push_back(std::move(b));
  }
  m.values.reserve(poses.size() * m.channels);
  for (std::size_t f = 0; f < poses.size(); ++f) {
    if (poses[f].size() != nj) throw std::invalid_argument("to_bvh: pose " + std::to_string(f) + " has the wrong size");
    const RootKey& r = root[f];
    const dquat yaw = rot_y(r.heading);
    const dvec3 hip = dvec3(r.translation) + yaw * dvec3(body.joints[0].centre);
    for (int a = 0; a < 3; ++a) m.values.push_back(static_cast<float>(hip[a] * cm));
    const glm::vec3 root_angles = rotation_angles(glm::quat(yaw * joint_q(poses[f][0])), poses[f][0]);
    for (std::size_t j = 0; j < nj; ++j) {
      const glm::vec3 a = j == 0 ? root_angles : poses[f][j];
      for (int k = 0; k < 3; ++k) m.values.push_back(static_cast<float>(a[k] / kDegree));
    }
  }
  return m;
}

}  // namespace simhuman::systems
