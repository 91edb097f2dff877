// Levels of detail by distance to the camera, without OpenGL: the rule the renderer
// picks a human's mesh level by (FrameOptions::lod_distances), and the same rule
// for the joint level of detail (BodyAsset::lod_fixed, systems::set_joint_lod), so
// that a crowd's far humans also cost the simulation fewer moving joints. The
// renderer never changes the world; whoever runs the simulation calls
// update_joint_lods with the camera's eye when it wants that.
#pragma once
#include <cstddef>
#include <span>

#include <glm/vec3.hpp>

#include "ecs/world.hpp"

namespace simhuman::render {

/// The level for a distance: how many of the ascending thresholds (metres) it
/// exceeds, at most `coarsest`.
std::size_t level_for_distance(std::span<const float> thresholds, float distance, std::size_t coarsest);

/// Joint-level thresholds (metres) for update_joint_lods: beyond 15 m collars,
/// hands, feet and neck hold still (level 1), beyond 40 m also the spine, head and
/// forearms (level 2); a standing human is then under 100 and 40 pixels tall at 720p.
inline constexpr float kJointLodDistances[] = {15.0f, 40.0f};

/// Sets every person's joint level of detail by the distance from `eye` to where it
/// stands (RootTransform), capped at its body's deepest level, calling
/// systems::set_joint_lod only for those whose level changes. Returns how many changed.
std::size_t update_joint_lods(ecs::World& w, glm::vec3 eye, std::span<const float> thresholds = kJointLodDistances);

}  // namespace simhuman::render
