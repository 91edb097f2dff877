// Uses the installed package: simhuman::ecs (a World round trip), simhuman::simulation
// (the facade drops a ball in the room) and simhuman::render (a camera name round
// trip; the renderer itself is only linked, not run: it needs a GL context, and
// linking it is what proves libepoxy resolves through the package config).
#include <cstdio>
#include <string_view>

#include "app/sim/simulation.hpp"
#include "components/physics.hpp"
#include "ecs/world.hpp"
#include "systems/render/camera.hpp"
#include "systems/render/renderer.hpp"

namespace {
struct Mass {
  double kg;
};

bool ecs_round_trip() {
  simhuman::ecs::World w;
  const simhuman::ecs::Entity e = w.create();
  w.add<Mass>(e, Mass{72.5});
  return w.alive(e) && w.has<Mass>(e) && w.get<Mass>(e).kg == 72.5 && w.size() == 1;
}

bool ball_falls() {
  simhuman::Simulation sim;
  const simhuman::ecs::Entity ball = sim.add_ball({0, 2, 0});
  sim.step(0.25);
  const double y = sim.world().get<simhuman::BallState>(ball).position.y;
  return y < 2.0 && y > 0.0;
}

bool camera_names() {
  const auto mode = simhuman::render::parse_camera_mode("trace");
  return mode && std::string_view(simhuman::render::camera_mode_name(*mode)) == "trace";
}
}  // namespace

int main(int argc, char**) {
  if (argc > 1000) simhuman::render::Renderer renderer;  // linked, never run (no GL context here)
  if (!ecs_round_trip()) {
    std::fprintf(stderr, "consumer: World round trip failed\n");
    return 1;
  }
  if (!ball_falls()) {
    std::fprintf(stderr, "consumer: Simulation did not drop the ball\n");
    return 1;
  }
  if (!camera_names()) {
    std::fprintf(stderr, "consumer: render camera names do not round-trip\n");
    return 1;
  }
  std::printf("consumer: ok\n");
  return 0;
}
