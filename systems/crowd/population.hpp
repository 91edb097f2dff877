// Populating a crowd scene: a bounded set of body templates (generated bodies of
// both sexes, statures and builds drawn from the ANSUR II figures, each shared by
// many people) and people placed in the plan's spawn regions, each with a free
// walking speed drawn from the documented distribution (docs/crowds.md, "People").
//
// Everything is drawn from the seed in a fixed order, so a scene spawns the same
// people in the same places on every run, whatever the thread count.
//
//   auto templates = crowd::make_templates({.seed = 7, .templates = 16});
//   auto people = crowd::place_people(plan, templates, 7);      // throws CrowdError
//   crowd::spawn_people(world, plan, templates, people, {});
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "components/body_asset.hpp"
#include "components/floor_plan.hpp"
#include "components/walk.hpp"
#include "ecs/world.hpp"

namespace simhuman::crowd {

/// A crowd scene that cannot be built as asked (a region where the people do not
/// fit, a goal nobody can reach): the message names the region, goal or person.
struct CrowdError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One body shared by many people.
struct BodyTemplate {
  std::shared_ptr<const BodyAsset> body;
  std::shared_ptr<const GaitAsset> gait;
  bool female = false;
  float stature = 1.75f;  ///< m
  /// The body's radius in the floor plane, m: the mean of half its shoulder
  /// (bideltoid) breadth and half its chest depth (docs/crowds.md, "People").
  float radius = 0.2f;
};

struct TemplateOptions {
  std::uint64_t seed = 1;
  int templates = 16;    ///< 0 .. 64, half of them women (rounded down)
  bool reduced = false;  ///< the reduced (crowd) mesh: with mitten hands about 3,600 triangles instead of 15,800
  /// Hands with finger joints (49 joints a body); false: the mitten hand (19), the
  /// fingers folded into it. A crowd tick with fingers costs about a fifth more
  /// (BM_Crowd/1000: 3.05 against 2.57 ms; skeleton and walk pose 2.6 times the joints).
  bool fingers = false;
  /// With the full mesh, the reduced one as its mesh level of detail 1
  /// (BodyAsset::mesh_lods): the renderer draws people farther than
  /// render::FrameOptions::lod_distances with it.
  bool mesh_lods = true;
};
/// A template of a body from a file (io::load_model_with_joints: an imported glTF
/// character, a .dat body): its gait from the generator's key postures, its stature
/// its rest height, its radius measured from its chest and shoulders as for the
/// generated bodies. Throws CrowdError naming the file when it cannot be loaded or
/// walk (a body without the project's leg joints).
BodyTemplate template_from_file(const std::filesystem::path& file, bool female);

/// The templates: statures spread over the ANSUR II distribution of each sex (the
/// quantiles (i + ½)/n of the normal, so even 8 per sex cover it), BMI drawn from
/// its distribution, shape and colours from the seed. Deterministic. Throws
/// CrowdError for a template count outside 1 .. 64.
std::vector<BodyTemplate> make_templates(const TemplateOptions& options);

/// Where one person starts and who it is.
struct Placement {
  glm::vec2 position{0.0f};  ///< floor m
  std::uint16_t region = 0;
  std::uint16_t body = 0;    ///< index into the templates
  float free_speed = 1.34f;  ///< m/s
  double start_time = 0;     ///< s (pre-movement time)
};

/// Places every region's people (region_people: its count, or density × area) on
/// the free floor of the region, none within `radius` (at least the widest body's
/// radius; plus 1 cm) of a wall, obstacle, closed door, the floor's edge or another
/// person, in a jittered lattice.
/// Bodies: a woman with probability female_share, then a template of that sex;
/// free speed: the region's, or drawn per sex (docs/crowds.md). Throws CrowdError
/// naming the region when its people do not fit, and for a region outside the floor.
std::vector<Placement> place_people(const FloorPlan& plan, std::span<const BodyTemplate> templates, std::uint64_t seed,
                                    float radius = 0);

struct SpawnOptions {
  /// Full humans on the walk machine (true), or PointMovers (the behaviour level of
  /// detail; bodies are still there, standing in the rest pose).
  bool walkers = true;
  /// Only these people (indices into `people`, each its CrowdMember::id), in this
  /// order; empty: everyone.
  std::span<const std::uint32_t> only{};
};
/// Spawns the people: a person (spawn_person) with the template's body, a Walker
/// (attach_walker, unless PointMover), and the crowd components (CrowdMember with
/// id = index in `people`, CrowdMotion, PreferredVelocity, RequestedVelocity,
/// NavPath, VelocityWalker or PointMover). Returns the entities in `people` order
/// (in `only` order when given).
std::vector<ecs::Entity> spawn_people(ecs::World& w, const FloorPlan& plan, std::span<const BodyTemplate> templates,
                                      std::span<const Placement> people, const SpawnOptions& options = {});

}  // namespace simhuman::crowd
