// Spawning humans: a person entity with one joint entity per node of the body's
// joint tree, linked in the ECS hierarchy (person -> root joint -> ...), each joint
// carrying its Joint state and, when it moves a segment, the segment's bounding
// cylinder. The BodyAsset is shared: a thousand humans of one body hold one copy.
#pragma once
#include <memory>

#include "components/body_asset.hpp"
#include "components/person.hpp"
#include "ecs/world.hpp"

namespace simhuman::systems {

/// Creates a person standing at `root`. Joints start at the rest pose (zero angles).
ecs::Entity spawn_person(ecs::World& w, std::shared_ptr<const BodyAsset> body, RootTransform root = {});

/// Switches a person's joint level of detail (0 = every joint moves; see
/// BodyAsset::lod_fixed). Joints that become fixed keep their current angles until
/// the level is lowered again. Throws ecs::Error for an unknown level or a non-person.
void set_joint_lod(ecs::World& w, ecs::Entity person, int level);

/// The joint entity of `person` with that name, or null_entity.
ecs::Entity find_joint(const ecs::World& w, ecs::Entity person, std::string_view name);

}  // namespace simhuman::systems
