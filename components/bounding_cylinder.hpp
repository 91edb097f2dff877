// The bounding cylinder of a segment (dissertation, Design §6.1): fitted once to the
// segment's rest-pose mesh and then carried along by the segment's joint matrix.
#pragma once
#include <cstdint>
#include <span>

#include <glm/vec3.hpp>

namespace simhuman {

struct BoundingCylinder {
  std::uint8_t axis = 1;   ///< 0 = x, 1 = y, 2 = z: the bounding box's largest extent
  glm::vec3 centre{0.0f};  ///< centre of the bounding box, model space (rest pose), metres
  float length = 0;        ///< the bounding box's extent along `axis`, metres
  float radius = 0;        ///< a quarter of the sum of the other two extents, metres
  friend bool operator==(const BoundingCylinder&, const BoundingCylinder&) = default;
};

/// Fits a cylinder to points as Design §6.1 does: axis-aligned bounding box; axis
/// along its largest extent (ties go to y, then x); length that extent; radius a
/// quarter of the sum of the other two extents. No points gives a zero cylinder.
BoundingCylinder fit_bounding_cylinder(std::span<const glm::vec3> points);

}  // namespace simhuman
