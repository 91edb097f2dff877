// Scene -> world (see scene_world.hpp).
#include "app/sim/scene_world.hpp"

#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/physics.hpp"
#include "io/model_file.hpp"
#include "io/posture_file.hpp"
#include "systems/physics.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

namespace simhuman::app {

std::shared_ptr<const BodyAsset> BodyCache::get(const std::filesystem::path& model) {
  std::error_code ec;
  std::filesystem::path key = std::filesystem::weakly_canonical(model, ec);
  if (ec) key = model;
  auto it = bodies_.find(key);
  if (it != bodies_.end()) return it->second;
  auto asset = make_body_asset(io::load_model_with_joints(model));
  bodies_.emplace(key, asset);
  return asset;
}

void apply_posture(ecs::World& w, ecs::Entity person, const Posture& posture) {
  for (const JointAngles& ja : posture.joints) {
    const ecs::Entity j = systems::find_joint(w, person, ja.joint);
    if (j.is_null() && w.get<Person>(person).joints.empty())
      throw ecs::Error("posture '" + posture.name + "' names joint '" + ja.joint +
                       "', but the body has no joints (a plain VRML model holds only meshes: load its joint "
                       "hierarchy file, the .dat, instead)");
    if (j.is_null()) throw ecs::Error("posture '" + posture.name + "' names joint '" + ja.joint + "' the body lacks");
    w.get<Joint>(j).set_angles(ja.angles);
  }
}

SceneLoaders file_loaders(BodyCache& cache) {
  return SceneLoaders{[&cache](const std::filesystem::path& p) { return cache.get(p); },
                      [](const std::filesystem::path& p, const BodyModel& body) { return io::read_posture(p, &body); }};
}

SceneWorld build_scene_world(ecs::World& w, const io::Scene& scene, const SceneLoaders& load,
                             const SceneWorldOptions& options) {
  SceneWorld out;
  systems::add_room(w, scene.room.half_x, scene.room.half_z, scene.room.restitution, scene.room.friction);
  PhysicsSettings& ps = w.emplace_resource<PhysicsSettings>();
  ps.gravity = scene.physics.gravity;
  ps.air_density = scene.physics.air_density;
  ps.limb_restitution = scene.physics.limb_restitution;
  for (const io::SceneHuman& h : scene.humans) {
    // Errors in the files the scene names say where the scene names them.
    std::shared_ptr<const BodyAsset> body;
    try {
      body = load.body(h.model);
    } catch (...) {
      io::rethrow_in_scene(h.model_field);
    }
    const ecs::Entity p = systems::spawn_person(w, body, RootTransform{h.position, h.heading});
    if (!options.posture_override.empty()) {
      apply_posture(w, p, load.posture(options.posture_override, body->model));
    } else if (!h.posture.empty()) {
      try {
        apply_posture(w, p, load.posture(h.posture, body->model));
      } catch (...) {
        io::rethrow_in_scene(h.posture_field);
      }
    }
    out.humans.push_back(p);
  }
  systems::attach_skeletons(w);
  systems::update_skeletons(w);
  for (const io::SceneBall& b : scene.balls) {
    RigidBall rb;
    rb.radius = b.radius;
    rb.mass = b.mass;
    rb.restitution = b.restitution;
    rb.sliding_friction = b.sliding_friction;
    rb.rolling_friction = b.rolling_friction;
    out.balls.push_back(systems::spawn_ball(w, rb, b.position, b.velocity, options.log_apex));
  }
  return out;
}

}  // namespace simhuman::app
