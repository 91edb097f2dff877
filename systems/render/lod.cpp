// Levels of detail by distance (see lod.hpp).
#include "systems/render/lod.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "components/person.hpp"
#include "systems/spawn.hpp"

namespace simhuman::render {

std::size_t level_for_distance(std::span<const float> thresholds, float distance, std::size_t coarsest) {
  std::size_t l = 0;
  while (l < thresholds.size() && distance > thresholds[l]) ++l;
  return std::min(l, coarsest);
}

std::size_t update_joint_lods(ecs::World& w, glm::vec3 eye, std::span<const float> thresholds) {
  std::vector<std::pair<ecs::Entity, int>> changes;  // set_joint_lod writes joints: not while iterating persons
  w.each<const Person, const RootTransform>([&](ecs::Entity e, const Person& p, const RootTransform& r) {
    if (!p.body || p.body->lod_fixed.empty()) return;
    const auto level = static_cast<int>(
        level_for_distance(thresholds, glm::length(r.translation - eye), p.body->lod_fixed.size() - 1));
    if (level != p.joint_lod) changes.emplace_back(e, level);
  });
  for (const auto& [e, level] : changes) systems::set_joint_lod(w, e, level);
  return changes.size();
}

}  // namespace simhuman::render
