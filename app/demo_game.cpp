// The two-human game's setup (app/demo_game.hpp).
#include "app/demo_game.hpp"

#include <cmath>
#include <stdexcept>

#include "components/agent.hpp"
#include "components/physics.hpp"
#include "io/scene.hpp"
#include "systems/actions.hpp"

namespace simhuman::app {

namespace {

/// Starts the game as the dissertation's does, with one of them trying to catch the
/// ball: it is tossed from where it is to the nearer human's hands (a serve, not
/// counted as a throw).
void serve(DemoGame& g) {
  ecs::World& w = *g.scene.world;
  const ecs::Entity ball = g.scene.balls[0];
  BallState& b = w.get<BallState>(ball);
  ecs::Entity to = g.scene.humans[0];
  for (ecs::Entity h : g.scene.humans)
    if (glm::length(glm::dvec3(w.get<RootTransform>(h).translation) - b.position) <
        glm::length(glm::dvec3(w.get<RootTransform>(to).translation) - b.position))
      to = h;
  const RootTransform& r = w.get<RootTransform>(to);
  const Agent& a = w.get<Agent>(to);
  const glm::vec3 aim = r.translation + glm::vec3(std::sin(r.heading), 0, std::cos(r.heading)) * 0.38f +
                        glm::vec3(0, a.actions->shoulder_height - 0.22f, 0);
  const double flight = 0.9;
  b.velocity = systems::throw_velocity(b.position, glm::dvec3(aim), flight, w.resource<PhysicsSettings>(),
                                       w.get<RigidBall>(ball));
  b.resting = false;
  BallPlay& play = w.get<BallPlay>(ball);
  play.in_flight = true;
  play.receiver = to;
  play.thrower = ecs::null_entity;
  play.chaser = ecs::null_entity;
  play.aim = aim;
}

}  // namespace

DemoGame make_demo_game(const DemoGameOptions& o) {
  const std::filesystem::path path = o.scene.empty() ? data_dir() / "scenes" / "room.json"
                                                     : std::filesystem::path(o.scene);
  const io::Scene scene = io::read_scene(path);
  DemoGame g;
  g.scene = build_render_scene(scene);
  g.half_x = scene.room.half_x;
  g.half_z = scene.room.half_z;
  if (g.scene.humans.size() < 2 || g.scene.balls.empty())
    throw std::runtime_error(path.string() + ": the demo needs two humans and a ball, the scene has " +
                             std::to_string(g.scene.humans.size()) + " humans and " +
                             std::to_string(g.scene.balls.size()) + " balls");
  SimulationOptions so;
  so.threads = o.threads;
  so.data_dir = data_dir();
  g.sim = std::make_unique<Simulation>(*g.scene.world, so);
  for (ecs::Entity h : g.scene.humans) g.sim->make_actor(h);
  g.sim->play_catch(g.scene.humans[0], g.scene.humans[1], g.scene.balls[0]);
  // People do not throw perfectly: the catcher has to step for some of them.
  std::uint32_t seed = 0x2545F491u ^ static_cast<std::uint32_t>(o.seed);
  for (ecs::Entity h : g.scene.humans) {
    if (Agent* a = g.scene.world->try_get<Agent>(h)) {
      a->throw_spread = static_cast<float>(o.spread);
      a->kick_passes = o.kick_passes;
      a->rng = (seed = seed * 1664525u + 1013904223u) | 1u;
    }
  }
  if (o.serve) serve(g);
  return g;
}

}  // namespace simhuman::app
