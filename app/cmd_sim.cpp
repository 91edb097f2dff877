// `simhuman sim SCENE --seconds N --dt DT [--json]`: runs a scene's physics without
// rendering — the humans stand in their postures as obstacles — and prints, per
// ball, its final state and the apex height of every bounce, so the energy tests
// (apexes falling by the square of the effective restitution — the ball's times the
// floor's factor) can be checked by a user.
#include <cmath>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "app/command.hpp"
#include "app/sim/scene_world.hpp"
#include "ecs/scheduler.hpp"
#include "systems/physics.hpp"
#include "systems/plugins.hpp"
#include "systems/skeleton.hpp"

namespace {

using namespace simhuman;

struct SimOptions {
  std::string scene;
  double seconds = 10;
  double dt = 1.0 / 60;
  bool json = false;
  unsigned threads = 0;
};

void run(const SimOptions& o) {
  const io::Scene scene = io::read_scene(o.scene);
  ecs::World w;
  app::BodyCache cache;
  app::SceneWorldOptions options;
  options.log_apex = true;
  const app::SceneWorld sw = app::build_scene_world(w, scene, app::file_loaders(cache), options);
  // Only the posing (for the skeleton the cylinders hang on) and the ball physics.
  ecs::App app(w, {.threads = o.threads, .fixed_dt = o.dt, .max_fixed_steps = 1});
  app.add_plugin<systems::PosingPlugin>().add_plugin<systems::PhysicsPlugin>();
  const auto steps = static_cast<long long>(std::llround(o.seconds / o.dt));
  for (long long i = 0; i < steps; ++i) app.frame(o.dt);

  nlohmann::json out;
  out["scene"] = o.scene;
  out["seconds"] = static_cast<double>(steps) * o.dt;
  out["dt"] = o.dt;
  out["steps"] = steps;
  out["humans"] = sw.humans.size();
  out["balls"] = nlohmann::json::array();
  for (ecs::Entity e : sw.balls) {
    const BallState& s = w.get<BallState>(e);
    const RigidBall& b = w.get<RigidBall>(e);
    // Against the floor a bounce keeps restitution x the floor's factor of the speed.
    out["balls"].push_back({{"restitution", b.restitution},
                            {"effective_restitution", b.restitution * scene.room.restitution},
                            {"radius", b.radius},
                            {"position", {s.position.x, s.position.y, s.position.z}},
                            {"velocity", {s.velocity.x, s.velocity.y, s.velocity.z}},
                            {"resting", s.resting},
                            {"apex_heights", w.get<ApexLog>(e).heights}});
  }
  if (o.json) {
    std::cout << out.dump(2) << '\n';
    return;
  }
  std::printf("%s: %lld steps of %.5f s, %zu humans, %zu balls\n", o.scene.c_str(), steps, o.dt, sw.humans.size(),
              sw.balls.size());
  for (std::size_t i = 0; i < sw.balls.size(); ++i) {
    const auto& b = out["balls"][i];
    const std::vector<double> apex = b["apex_heights"];
    std::printf(
        "ball %zu (e = %.3f, x floor %.3f = %.3f): position (%.3f, %.3f, %.3f) m, velocity (%.3f, %.3f, %.3f) m/s%s\n",
        i, b["restitution"].get<double>(), scene.room.restitution, b["effective_restitution"].get<double>(),
        b["position"][0].get<double>(), b["position"][1].get<double>(), b["position"][2].get<double>(),
        b["velocity"][0].get<double>(), b["velocity"][1].get<double>(), b["velocity"][2].get<double>(),
        b["resting"].get<bool>() ? ", resting" : "");
    std::printf("  %zu apexes (height of the ball's bottom, m; ratio to the previous, expect e^2 = %.4f):\n",
                apex.size(), std::pow(b["effective_restitution"].get<double>(), 2));
    for (std::size_t k = 0; k < apex.size() && k < 12; ++k)
      std::printf("    %2zu  %.4f%s\n", k, apex[k],
                  k ? ("  x" + std::to_string(apex[k] / apex[k - 1]).substr(0, 6)).c_str() : "");
  }
}

void setup(CLI::App& root) {
  auto o = std::make_shared<SimOptions>();
  CLI::App* cmd = root.add_subcommand("sim", "Run a scene's physics without rendering and report every ball");
  cmd->add_option("scene", o->scene, "Scene file (JSON, see io/scene.hpp)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--seconds", o->seconds, "Simulated seconds")->check(simhuman::app::FiniteRange(0.0, 1e6));
  cmd->add_option("--dt", o->dt, "Step length in seconds")->check(simhuman::app::FiniteRange(1e-5, 0.1));
  cmd->add_option("--threads", o->threads, "Threads (0: all cores)")->check(CLI::Range(0u, 256u));
  cmd->add_flag("--json", o->json, "Print JSON: a balls array with restitution, position, velocity, apex_heights");
  cmd->callback([o] { run(*o); });
}

const simhuman::app::RegisterCommand registered{"sim", setup};

}  // namespace
