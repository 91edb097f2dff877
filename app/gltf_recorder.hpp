// Recording a world for glTF export (io/gltf_file.hpp): the people's joint angles
// and roots and the balls' positions, sampled frame by frame; what `simhuman export`
// and `simhuman mocap --glb` write.
#pragma once
#include <map>
#include <memory>
#include <vector>

#include "components/body_asset.hpp"
#include "components/skin.hpp"
#include "ecs/world.hpp"
#include "io/gltf_file.hpp"

namespace simhuman::app {

/// Samples a world's people (named person_0, person_1, ... in the order given) and
/// balls (ball_0, ...) into an export; each body gets its linear blend skin.
class GltfRecorder {
 public:
  GltfRecorder(const ecs::World& w, std::vector<ecs::Entity> people, std::vector<ecs::Entity> balls);
  /// One frame at simulated time t (s, increasing). A person or ball no longer in
  /// the world (a crowd's who left) keeps its last frame.
  void sample(const ecs::World& w, double t);
  const io::GltfExport& result() const { return e_; }

 private:
  std::vector<ecs::Entity> people_, balls_;
  std::map<const BodyAsset*, std::size_t> body_of_;
  std::vector<std::shared_ptr<const BodyAsset>> assets_;  // keeps the models alive
  std::vector<std::shared_ptr<const SkinAsset>> skins_;
  io::GltfExport e_;
};

}  // namespace simhuman::app
