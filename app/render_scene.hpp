// What `simhuman render` and `simhuman view` show: an ECS world built from a scene
// file (io/scene.hpp) or from a single model file, with the renderer's stage (room,
// lights) and the scene's camera. A crowd scene (a plan with regions,
// docs/crowds.md) is a crowd::CrowdRun instead: the people spawned exactly as
// `simhuman crowd` spawns them, the plan drawn (app/crowd_view.hpp), the world the
// run's own; stepping RenderScene::crowd moves them.
//
// Models: a scene human's model path is loaded with io::load_model_with_joints (a
// .wrl with its .dat beside it gets the .dat's joints). When the file
// does not exist and its stem is "man" or "woman", and the body generator
// (io/bodygen.hpp) is part of the build, the body is generated instead; likewise a
// missing posture file whose stem names a keyframe ("walk1", "bend", ...).
// A body gets its reduced mesh as its mesh level of detail (BodyAsset::mesh_lods,
// drawn for far humans): the file beside it with "_reduced" after the stem
// (data/man.dat -> data/man_reduced.dat), or the generator's reduced body.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "components/body_asset.hpp"
#include "components/posture.hpp"
#include "ecs/world.hpp"
#include "io/scene.hpp"
#include "systems/crowd/run.hpp"
#include "systems/render/camera.hpp"
#include "systems/render/renderer.hpp"

namespace simhuman::app {

struct RenderScene {
  /// The world drawn; for a crowd scene it points into `crowd` (and keeps it alive).
  std::shared_ptr<ecs::World> world = std::make_shared<ecs::World>();
  render::Stage stage;
  render::OrbitCamera camera;
  render::CameraMode mode = render::CameraMode::standard;
  std::vector<ecs::Entity> humans;  ///< person entities, in scene order
  std::vector<ecs::Entity> balls;
  /// A crowd scene's run (null for other scenes) and the scene it was built from.
  std::shared_ptr<crowd::CrowdRun> crowd;
  std::shared_ptr<const io::Scene> source;
  /// The person the Trace camera follows unless told otherwise (the crowd's
  /// camera_follow); −1: none.
  int follow = -1;
  /// A crowd scene's overview of its plan (the standard camera there).
  render::OrbitCamera overview;
};

/// Puts the Trace camera on person `person` of a crowd scene, at the crowd's trace
/// distance and pitch (app/crowd_view.hpp); for other scenes only the mode changes.
void follow_person(RenderScene& rs, int person);
/// Steps a crowd scene's run by `seconds` (whole ticks) and updates the stage's
/// fires and closed doors; `carry` holds the part of a tick left over between calls.
void advance_crowd(RenderScene& rs, double seconds, double& carry);

/// Loads a body (with the man/woman fallback and the reduced level above), once per
/// file. Throws with the path named.
std::shared_ptr<const BodyAsset> load_render_body(const std::filesystem::path& model);
/// Reads a posture for a body (with the keyframe fallback above).
Posture load_render_posture(const std::filesystem::path& file, const BodyModel& body);

/// A scene file (.json), or a model (.dat/.wrl) shown alone in the default room.
/// `posture` (optional) applies to every human. Throws on bad input.
RenderScene load_render_scene(const std::filesystem::path& input, const std::filesystem::path& posture = {});
/// Builds from an already parsed scene.
RenderScene build_render_scene(const io::Scene& scene, const std::filesystem::path& posture = {});

/// Where the shipped data lives: $SIMHUMAN_DATA, else the source tree's data/.
std::filesystem::path data_dir();

}  // namespace simhuman::app
