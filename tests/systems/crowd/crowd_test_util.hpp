// Helpers shared by the crowd tests: rectangles and a small set of body templates
// (made once per test binary: generating bodies takes a while).
#pragma once
#include <vector>

#include "components/floor_plan.hpp"
#include "systems/crowd/population.hpp"

namespace simhuman::crowd::test {

/// The rectangle [x0, x1] × [z0, z1], counter-clockwise.
inline PlanPolygon rect(float x0, float z0, float x1, float z1) { return {{x0, z0}, {x1, z0}, {x1, z1}, {x0, z1}}; }

/// Four reduced-mesh templates (two men, two women), seed 3.
inline const std::vector<BodyTemplate>& four_templates() {
  static const std::vector<BodyTemplate> t = make_templates({.seed = 3, .templates = 4, .reduced = true});
  return t;
}

}  // namespace simhuman::crowd::test
