// Keyframed motion (dissertation, Design §4.3): a pose is one set of joint angles
// for a body, a clip is a list of poses with durations, and a KeyframePlayer on a
// person plays a clip onto its joints. Poses and clips are shared, immutable assets
// (one per body, like BodyAsset); the player is the per-human state.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "components/person.hpp"

namespace simhuman {

/// How a joint's three angles move from one key to the next.
enum class Interpolation : std::uint8_t {
  euler_linear,  ///< the dissertation's R + t·(R′ − R) on each of rx, ry, rz
  quaternion,    ///< spherical interpolation of the joint's rotation (shortest arc, no flips at ±π)
};

/// Time warp applied to the fraction t ∈ [0, 1] of a key's duration.
enum class Easing : std::uint8_t {
  linear,       ///< t
  ease_in_out,  ///< smoothstep 3t² − 2t³: starts and ends at rest
  ease_in,      ///< t²
  ease_out,     ///< 1 − (1 − t)²
};

/// One key pose of a body: angles for every joint (BodyModel joint order), and which
/// joints the pose sets; joints it does not set are left to other systems.
struct PoseKey {
  std::string name;                ///< e.g. "walk1"
  std::vector<glm::vec3> angles;   ///< radians, one per joint of the body
  std::vector<std::uint8_t> mask;  ///< 1 where the pose sets the joint, one per joint
};

/// Where a clip's root is at one key: RootTransform's fields in the clip's own frame
/// (a motion capture's floor). The player lays this frame down where the person stood
/// when the clip began (systems::root_motion_system).
struct RootKey {
  glm::vec3 translation{0.0f};  ///< the model's origin, m: x and z on the floor, y its height above it
  float heading = 0;            ///< radians about +Y
};

/// A keyframed motion: reach keys[0] from wherever the joints are, then each next key.
struct KeyframeClip {
  struct Key {
    std::shared_ptr<const PoseKey> pose;
    float duration = 0.5f;  ///< seconds to move from the previous key (or the start pose) to this one
    Easing easing = Easing::ease_in_out;
  };
  std::string name;  ///< e.g. "throw"
  std::vector<Key> keys;
  bool loop = false;  ///< after the last key, go on to keys[0] again
  /// Root motion, one per key, or empty for a clip that leaves the root alone (a
  /// throw, a kick). A captured walk carries the body with it.
  std::vector<RootKey> root;
};

/// On a person: plays a clip onto the joints its keys set.
struct KeyframePlayer {
  std::shared_ptr<const KeyframeClip> clip;
  Interpolation interpolation = Interpolation::quaternion;
  /// Seconds since the clip started. After its first pass a looping clip of length L
  /// keeps this in [L, 2L), so the float does not lose precision over hours.
  float time = 0;
  float speed = 1;               ///< playback rate (1 = the durations as written)
  std::vector<glm::vec3> start;  ///< the joint angles when the clip started (filled by the system)
  std::uint32_t key = 0;         ///< index of the key being approached
  bool finished = false;         ///< set when a clip that does not loop has reached its last key
  // Kept by systems::root_motion_system for clips with root motion: where the clip's
  // frame lies in the world (a turn by `root_yaw`, then the clip's key 0 at
  // `root_origin`), renewed at each pass of a loop so the motion goes on from where
  // the last pass ended.
  RootTransform root_start{};   ///< where the person stood when the clip began
  glm::vec3 root_origin{0.0f};  ///< world position of the clip's key 0 (x, z) this pass
  float root_yaw = 0;           ///< radians the clip's frame is turned by this pass
  std::uint32_t root_pass = 0;  ///< passes of the loop begun after the first
  std::uint32_t root_key = 0;   ///< the key approached at the last tick
  bool root_started = false;    ///< root_start has been taken
};

}  // namespace simhuman
