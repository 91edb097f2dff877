// Building an ECS world from a scene file: the room's planes, the physics settings,
// one person per scene human (bodies loaded once per file and shared), its posture,
// skeleton and limb cylinders, and the balls. Used by `simhuman sim` (and by the
// renderer and viewer once they load scenes).
#pragma once
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "components/body_asset.hpp"
#include "components/posture.hpp"
#include "ecs/world.hpp"
#include "io/scene.hpp"

namespace simhuman::app {

/// Loaded bodies (io::load_model_with_joints), keyed by canonical path, so humans of
/// one file share one asset.
class BodyCache {
 public:
  std::shared_ptr<const BodyAsset> get(const std::filesystem::path& model);

 private:
  std::map<std::filesystem::path, std::shared_ptr<const BodyAsset>> bodies_;
};

struct SceneWorld {
  std::vector<ecs::Entity> humans;  ///< person entities, in scene order
  std::vector<ecs::Entity> balls;   ///< ball entities, in scene order
};

/// How a scene's files become assets; the renderer substitutes loaders that can
/// also generate the shipped bodies and keyframes.
struct SceneLoaders {
  std::function<std::shared_ptr<const BodyAsset>(const std::filesystem::path&)> body;
  std::function<Posture(const std::filesystem::path&, const BodyModel&)> posture;
};
/// Loaders that read files: bodies through `cache`, postures with io::read_posture.
SceneLoaders file_loaders(BodyCache& cache);

struct SceneWorldOptions {
  bool log_apex = false;                   ///< give every ball an ApexLog
  std::filesystem::path posture_override;  ///< when set, applied to every human instead of theirs
};

/// Populates w from the scene (w should be empty). Throws on unreadable models or
/// postures, with the file named.
SceneWorld build_scene_world(ecs::World& w, const io::Scene& scene, const SceneLoaders& load,
                             const SceneWorldOptions& options = {});

/// Applies a posture's angles (clamped to the limits) to a person's joints.
void apply_posture(ecs::World& w, ecs::Entity person, const Posture& posture);

}  // namespace simhuman::app
