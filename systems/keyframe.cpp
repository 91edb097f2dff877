// Keyframe interpolation and the keyframe player system (systems/keyframe.hpp).
//
// The angle <-> quaternion conversions are done in double: the decomposition reads
// small differences of matrix entries near gimbal lock, and float there would turn
// rounding into visible twitches of rx and rz.
#include "systems/keyframe.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "ecs/error.hpp"
#include "ecs/world.hpp"

namespace simhuman::systems {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2 * std::numbers::pi;
// Below this |cos ry| the rotation is treated as gimbal-locked: rx and rz are then
// only determined as a sum (or difference), the matrix entries rx would be read from
// are within a factor 100 of float rounding (~1e-7), so rx is taken from `near`
// instead (and rz solved for it); the rotation that gives is off by < 1e-5·|Δrx|.
constexpr double kGimbalLock = 1e-5;

// x + 2πk for the integer k that brings it nearest to `near`.
double shift_near(double x, double near) { return x + kTwoPi * std::round((near - x) / kTwoPi); }

// Rx(a)·Ry(b)·Rz(c) = R; R(r, c) is row r, column c (glm stores columns: m[c][r]).
struct Rot {
  glm::dmat3 m;
  double operator()(int r, int c) const { return m[c][r]; }
};

// Given rx = a (as its cosine and sine), the b and c that best reproduce R (exact when
// a is one of R's rx): Rx(−a)·R = Ry(b)·Rz(c), whose row 1 is (sin c, cos c, 0) and
// column 2 is (sin b, 0, cos b).
glm::dvec2 solve_given_x(const Rot& R, double ca, double sa) {
  // Row 1 and row 2 of Rx(−a) are (0, ca, sa) and (0, −sa, ca).
  const double m10 = ca * R(1, 0) + sa * R(2, 0);
  const double m11 = ca * R(1, 1) + sa * R(2, 1);
  const double m22 = -sa * R(1, 2) + ca * R(2, 2);
  return {std::atan2(R(0, 2), m22), std::atan2(m10, m11)};
}

double distance2(glm::dvec3 a, glm::dvec3 b) {
  const glm::dvec3 d = a - b;
  return d.x * d.x + d.y * d.y + d.z * d.z;
}

std::string pose_label(const PoseKey* pose) { return pose ? "'" + pose->name + "'" : "(null)"; }

// Why `clip` cannot play on a body of `joints` joints, or "" when it can.
// Checked every tick, so the common case builds no strings.
bool root_ok(const KeyframeClip& clip) {
  if (clip.root.empty()) return true;
  if (clip.root.size() != clip.keys.size()) return false;
  for (const RootKey& r : clip.root)
    if (!std::isfinite(r.translation.x) || !std::isfinite(r.translation.y) || !std::isfinite(r.translation.z) ||
        !std::isfinite(r.heading))
      return false;
  return true;
}

bool clip_ok(const KeyframeClip* clip, std::size_t joints) {
  if (!clip || clip->keys.empty() || !root_ok(*clip)) return false;
  for (const KeyframeClip::Key& k : clip->keys)
    if (!k.pose || k.pose->angles.size() != joints || k.pose->mask.size() != joints || !std::isfinite(k.duration) ||
        k.duration < 0)
      return false;
  return true;
}

std::string clip_problem(const KeyframeClip* clip, std::size_t joints) {
  if (!clip) return "the clip is null";
  if (clip_ok(clip, joints)) return {};
  const std::string name = "clip '" + clip->name + "'";
  if (clip->keys.empty()) return name + " has no keys (expected at least one)";
  if (!root_ok(*clip))
    return name + " has " + std::to_string(clip->root.size()) + " root keys for " + std::to_string(clip->keys.size()) +
           " keys (expected none, or one finite RootKey per key)";
  for (std::size_t i = 0; i < clip->keys.size(); ++i) {
    const KeyframeClip::Key& k = clip->keys[i];
    const std::string key = name + " key " + std::to_string(i);
    if (!k.pose) return key + " has no pose";
    if (k.pose->angles.size() != joints || k.pose->mask.size() != joints)
      return key + " pose " + pose_label(k.pose.get()) + " has " + std::to_string(k.pose->angles.size()) +
             " angles and " + std::to_string(k.pose->mask.size()) + " mask entries, expected " +
             std::to_string(joints) + " (one per joint of the body)";
    if (!std::isfinite(k.duration) || k.duration < 0)
      return key + " has duration " + std::to_string(k.duration) + " (expected a finite number of seconds >= 0)";
  }
  return {};
}

// Where a clip is at time t: the key approached, counted over passes (pass·n + key),
// and the fraction of that key's duration done.
struct Place {
  std::size_t counter = 0;
  float fraction = 1;
  bool hold = false;  ///< past the end of a clip that does not loop (or of one of zero length)
};

Place locate(const KeyframeClip& clip, double total, double t) {
  const std::size_t n = clip.keys.size();
  std::size_t pass = 0;
  if (t >= total) {
    if (!clip.loop || !(total > 0)) return {n - 1, 1, true};
    pass = static_cast<std::size_t>(std::floor(t / total));
    t -= double(pass) * total;
    if (t >= total) {  // rounding in the division
      ++pass;
      t -= total;
    }
    t = std::max(t, 0.0);
  }
  double acc = 0;
  std::size_t i = 0;
  // Zero-duration keys are passed as soon as they are reached: they jump.
  while (i + 1 < n && t >= acc + clip.keys[i].duration) acc += clip.keys[i++].duration;
  const double d = clip.keys[i].duration;
  const float fraction = d > 0 ? static_cast<float>(std::clamp((t - acc) / d, 0.0, 1.0)) : 1.0f;
  return {pass * n + i, fraction, false};
}

// Where joint j leaves from on its way to key `key`: where the keys before left it,
// the latest earlier key that sets it (wrapping round on a loop after the first
// pass), else the start pose.
glm::vec3 leaving_angles(const KeyframeClip& clip, std::size_t key, std::size_t j, bool first_pass,
                         const glm::vec3& start) {
  const auto& keys = clip.keys;
  const std::size_t n = keys.size();
  std::size_t k = key;
  for (std::size_t step = 0; step < n; ++step) {
    if (k == 0) {
      if (first_pass) break;
      k = n;
    }
    --k;
    if (keys[k].pose->mask[j]) return keys[k].pose->angles[j];
  }
  return start;
}

}  // namespace

float ease(Easing e, float t) {
  // Written so that NaN goes to 0 and the end points are exact.
  if (!(t > 0)) return 0;
  if (!(t < 1)) return 1;
  switch (e) {
    case Easing::linear:
      return t;
    case Easing::ease_in_out:
      return t * t * (3 - 2 * t);
    case Easing::ease_in:
      return t * t;
    case Easing::ease_out:
      return 1 - (1 - t) * (1 - t);
  }
  return t;
}

glm::quat joint_rotation(glm::vec3 a) {
  const glm::dquat q = glm::angleAxis(double(a.x), glm::dvec3(1, 0, 0)) *
                       glm::angleAxis(double(a.y), glm::dvec3(0, 1, 0)) *
                       glm::angleAxis(double(a.z), glm::dvec3(0, 0, 1));
  return glm::quat(q);
}

glm::vec3 rotation_angles(const glm::quat& q, glm::vec3 near_f) {
  const glm::dvec3 near(near_f);
  glm::dquat dq(q);
  const double len = glm::length(dq);
  if (!(len > 0) || !std::isfinite(len))
    throw std::invalid_argument("rotation_angles: expected a non-zero finite quaternion");
  dq /= len;
  const Rot R{glm::mat3_cast(dq)};
  // Column 2 of Rx(a)·Ry(b)·Rz(c) is (sin b, −sin a cos b, cos a cos b).
  const double cb = std::sqrt(R(1, 2) * R(1, 2) + R(2, 2) * R(2, 2));
  double a0, ca, sa;
  if (cb < kGimbalLock) {
    a0 = near.x;
    ca = std::cos(a0);
    sa = std::sin(a0);
  } else {
    a0 = std::atan2(-R(1, 2), R(2, 2));
    ca = R(2, 2) / cb;
    sa = -R(1, 2) / cb;
  }
  const glm::dvec2 bc = solve_given_x(R, ca, sa);
  // The two branches: (a, b, c) and (a + π, π − b, c + π), each turned by whole turns
  // to lie nearest `near`.
  const glm::dvec3 s0{shift_near(a0, near.x), shift_near(bc.x, near.y), shift_near(bc.y, near.z)};
  const glm::dvec3 s1{shift_near(a0 + kPi, near.x), shift_near(kPi - bc.x, near.y), shift_near(bc.y + kPi, near.z)};
  return glm::vec3(distance2(s1, near) < distance2(s0, near) ? s1 : s0);
}

glm::vec3 interpolate_joint(glm::vec3 from, glm::vec3 to, float t, Interpolation how) {
  // The end points are returned as given, not as a round trip through a quaternion.
  if (!(t > 0)) return from;
  if (!(t < 1)) return to;
  const glm::vec3 lerp = from + t * (to - from);
  if (how == Interpolation::euler_linear) return lerp;
  // Both rotations about one and the same axis, less than half a turn apart: the
  // shortest arc is the plain angle lerp (exactly what the slerp below would give, up
  // to rounding), and most joints of a walk are such hinges or do not move at all.
  for (int axis = 0; axis < 3; ++axis) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    if (from[b] == 0 && from[c] == 0 && to[b] == 0 && to[c] == 0 && std::abs(to[axis] - from[axis]) <= kPi) return lerp;
  }
  const glm::quat qa = joint_rotation(from);
  glm::quat qb = joint_rotation(to);
  // q and −q are the same rotation: take the one on qa's side so the arc is the short one.
  if (glm::dot(qa, qb) < 0) qb = -qb;
  const glm::quat q = glm::normalize(glm::slerp(qa, qb, t));
  return rotation_angles(q, lerp);
}

void interpolate_pose(std::span<const glm::vec3> from, std::span<const glm::vec3> to, float t, Interpolation how,
                      std::span<glm::vec3> out) {
  if (from.size() != to.size() || from.size() != out.size())
    throw std::invalid_argument("interpolate_pose: expected from, to and out of one size, got " +
                                std::to_string(from.size()) + ", " + std::to_string(to.size()) + " and " +
                                std::to_string(out.size()));
  for (std::size_t i = 0; i < from.size(); ++i) out[i] = interpolate_joint(from[i], to[i], t, how);
}

std::shared_ptr<const PoseKey> make_pose(const BodyModel& body, const Posture& posture) {
  auto pose = std::make_shared<PoseKey>();
  pose->name = posture.name;
  pose->angles.assign(body.joints.size(), glm::vec3(0.0f));
  pose->mask.assign(body.joints.size(), 0);
  for (const JointAngles& ja : posture.joints) {
    const int j = body.find_joint(ja.joint);
    if (j < 0)
      throw std::invalid_argument("make_pose: posture '" + posture.name + "' sets joint '" + ja.joint +
                                  "', which body '" + body.name + "' does not have");
    if (!std::isfinite(ja.angles.x) || !std::isfinite(ja.angles.y) || !std::isfinite(ja.angles.z))
      throw std::invalid_argument("make_pose: posture '" + posture.name + "' joint '" + ja.joint +
                                  "' has a non-finite angle (expected finite radians)");
    pose->angles[static_cast<std::size_t>(j)] = ja.angles;
    pose->mask[static_cast<std::size_t>(j)] = 1;
  }
  return pose;
}

void play_clip(ecs::World& w, ecs::Entity person, std::shared_ptr<const KeyframeClip> clip, Interpolation how,
               float speed) {
  const Person* p = w.try_get<Person>(person);
  if (!p) {
    std::ostringstream os;
    os << "play_clip: " << person << " is not a person (expected an entity with a Person)";
    throw ecs::Error(os.str());
  }
  if (!p->body) throw ecs::Error("play_clip: the person has no BodyAsset");
  const std::string problem = clip_problem(clip.get(), p->body->model.joints.size());
  if (!problem.empty()) throw std::invalid_argument("play_clip: " + problem);
  if (!std::isfinite(speed) || speed < 0)
    throw std::invalid_argument("play_clip: speed " + std::to_string(speed) + " (expected a finite rate >= 0)");
  std::vector<glm::vec3> start;
  start.reserve(p->joints.size());
  for (ecs::Entity j : p->joints) start.push_back(w.get<Joint>(j).angles);
  KeyframePlayer player = make_player(std::move(clip), std::move(start), how, speed);
  if (const RootTransform* root = w.try_get<RootTransform>(person)) {
    player.root_start = *root;
    player.root_started = true;
  }
  w.set<KeyframePlayer>(person, std::move(player));
}

KeyframePlayer make_player(std::shared_ptr<const KeyframeClip> clip, std::vector<glm::vec3> start, Interpolation how,
                           float speed) {
  KeyframePlayer player;
  player.clip = std::move(clip);
  player.interpolation = how;
  player.speed = speed;
  player.start = std::move(start);
  return player;
}

void keyframe_system(ecs::Query<const Person, KeyframePlayer> players, ecs::Query<Joint> joints,
                     ecs::Res<const ecs::Time> time) {
  const double dt = time->dt;
  // Each player writes only its own person's joints, so persons run in parallel.
  players.par_each(
      [&](const Person& person, KeyframePlayer& pl) {
        const std::size_t nj = person.joints.size();
        // A player added by hand (not by play_clip) starts from where the joints are now.
        if (pl.start.size() != nj) {
          pl.start.resize(nj);
          for (std::size_t j = 0; j < nj; ++j) pl.start[j] = joints.get<Joint>(person.joints[j]).angles;
        }
        const KeyframeClip* clip = pl.clip.get();
        if (!clip_ok(clip, nj)) throw ecs::Error("keyframe_system: " + clip_problem(clip, nj));
        const auto& keys = clip->keys;
        const std::size_t n = keys.size();
        double total = 0;
        for (const auto& k : keys) total += k.duration;
        const bool loops = clip->loop && total > 0;

        // Nothing has been applied at time 0, so keys of zero duration at the start
        // count as still ahead.
        const std::size_t before = pl.time > 0 ? locate(*clip, total, pl.time).counter : 0;
        double t = std::max(0.0, double(pl.time) + dt * double(pl.speed));
        // A looping clip keeps its time in [total, 2·total) after the first pass, so a
        // clip that runs for hours keeps the float's precision.
        std::size_t dropped_passes = 0;
        if (loops && t >= 2 * total) {
          const double wrapped = total + std::fmod(t - total, total);
          dropped_passes = static_cast<std::size_t>(std::llround((t - wrapped) / total));
          t = wrapped;
        }
        pl.time = static_cast<float>(t);
        const Place now = locate(*clip, total, pl.time);
        const std::size_t key = now.counter % n;
        pl.key = static_cast<std::uint32_t>(key);
        pl.finished = now.hold && !clip->loop;
        const PoseKey& target = *keys[key].pose;

        // Keys passed since the last step (several when they are short or of zero
        // duration) end at their poses; this step's segment may not touch their joints.
        const std::size_t reached = now.counter + dropped_passes * n;
        if (reached > before) {
          for (std::size_t c = std::max(before, reached >= n ? reached - n : 0); c < reached; ++c) {
            const PoseKey& passed = *keys[c % n].pose;
            for (std::size_t j = 0; j < nj; ++j)
              if (passed.mask[j] && !target.mask[j]) joints.get<Joint>(person.joints[j]).set_angles(passed.angles[j]);
          }
        }

        const bool first_pass = now.counter < n;
        const float u = ease(keys[key].easing, now.fraction);
        for (std::size_t j = 0; j < nj; ++j) {
          if (!target.mask[j]) continue;
          const glm::vec3 from = u < 1 ? leaving_angles(*clip, key, j, first_pass, pl.start[j]) : pl.start[j];
          const glm::vec3 a = interpolate_joint(from, target.angles[j], u, pl.interpolation);
          joints.get<Joint>(person.joints[j]).set_angles(a);
        }
      },
      16);
}

namespace {

glm::vec2 turned(float yaw, glm::vec2 v) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  // RotY(yaw) on (x, z): x' = c·x + s·z, z' = −s·x + c·z.
  return {c * v.x + s * v.y, -s * v.x + c * v.y};
}

// Key `k` of the clip in the world, for the pass whose frame is (origin, yaw).
RootTransform world_root(const KeyframeClip& clip, std::size_t k, glm::vec3 origin, float yaw) {
  const RootKey& r = clip.root[k];
  const RootKey& r0 = clip.root[0];
  const glm::vec2 d = turned(yaw, {r.translation.x - r0.translation.x, r.translation.z - r0.translation.z});
  return {{origin.x + d.x, r.translation.y, origin.z + d.y}, r.heading + yaw};
}

}  // namespace

void root_motion_system(ecs::Query<KeyframePlayer, RootTransform> players) {
  players.par_each(
      [](KeyframePlayer& pl, RootTransform& root) {
        const KeyframeClip* clip = pl.clip.get();
        if (!clip || clip->root.empty() || clip->root.size() != clip->keys.size()) return;
        if (!pl.root_started) {
          pl.root_start = root;
          pl.root_started = true;
        }
        const std::size_t n = clip->keys.size();
        double total = 0;
        for (const auto& k : clip->keys) total += k.duration;
        const Place now = locate(*clip, total, pl.time);
        const std::size_t key = now.counter % n;
        // keyframe_system keeps a loop's time in [total, 2·total) after its first
        // pass, so a new pass shows as the key counter passing n, then as the key
        // index going back.
        const bool new_pass = pl.root_pass == 0 ? now.counter >= n : key < pl.root_key;
        if (pl.root_pass == 0 && !new_pass) {
          pl.root_origin = pl.root_start.translation;
          pl.root_yaw = pl.root_start.heading - clip->root[0].heading;
        }
        if (new_pass) {
          // Its key 0 is where the last pass's final key left the body.
          const RootTransform end = world_root(*clip, n - 1, pl.root_origin, pl.root_yaw);
          pl.root_yaw = end.heading - clip->root[0].heading;
          pl.root_origin = end.translation;
          ++pl.root_pass;
        }
        pl.root_key = static_cast<std::uint32_t>(key);
        const RootTransform to = world_root(*clip, key, pl.root_origin, pl.root_yaw);
        RootTransform from;
        if (key > 0)
          from = world_root(*clip, key - 1, pl.root_origin, pl.root_yaw);
        else if (pl.root_pass == 0)
          from = pl.root_start;
        else
          from = to;
        const float u = ease(clip->keys[key].easing, now.fraction);
        root.translation = from.translation + u * (to.translation - from.translation);
        root.heading = from.heading + u * (to.heading - from.heading);
      },
      64);
}

}  // namespace simhuman::systems
