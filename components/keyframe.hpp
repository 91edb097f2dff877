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
};

}  // namespace simhuman
