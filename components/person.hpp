// A person: the entity that owns one human's joints and refers to the body asset it
// shares with every other human of the same body.
#pragma once
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "components/body_asset.hpp"
#include "ecs/entity.hpp"

namespace simhuman {

struct Person {
  std::shared_ptr<const BodyAsset> body;  ///< shared, immutable
  std::vector<ecs::Entity> joints;        ///< one per BodyModel joint, same order (parents first)
  int joint_lod = 0;                      ///< current joint level of detail (see BodyAsset::lod_fixed)
};

/// Where a person stands: the root translation (metres, world space; the model's
/// origin, between the feet on the floor) and heading (radians about +Y, 0 = facing +Z).
struct RootTransform {
  glm::vec3 translation{0.0f};
  float heading = 0;
};

/// An angle (radians) brought into [-π, π]: the difference between two headings.
inline float wrap_angle(float a) {
  constexpr float pi = 3.14159265358979323846f;
  while (a > pi) a -= 2 * pi;
  while (a < -pi) a += 2 * pi;
  return a;
}

}  // namespace simhuman
