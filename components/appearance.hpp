// How one human looks beyond its body's shared mesh and colours: optional, on a
// person entity. The renderer passes it per instance, so a crowd of one body need
// not be a crowd of twins; a person without it is drawn in its body's own colours.
#pragma once
#include <glm/vec3.hpp>

namespace simhuman {

struct Appearance {
  /// Multiplies every face colour of the body (linear RGB, each channel usually
  /// 0..1.5; white draws the body's own colours).
  glm::vec3 tint{1.0f};
};

}  // namespace simhuman
