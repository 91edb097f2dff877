// The two-human ball game of `simhuman demo` (the dissertation's demonstration,
// Results §1.5), set up over a scene's world so that `simhuman demo` and `simhuman
// export --demo` play the same game: the room scene's man and woman as actors
// playing catch with its ball, their throws spread as people's are, the ball served.
#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "app/render_scene.hpp"
#include "app/sim/simulation.hpp"

namespace simhuman::app {

struct DemoGameOptions {
  std::string scene;  ///< the scene file; empty: data/scenes/room.json
  unsigned threads = 1;
  double spread = 0.25;     ///< m: standard deviation of where a throw comes down
  bool serve = true;        ///< toss the ball to the nearer human to start
  bool kick_passes = true;  ///< a dropped ball is kicked to the other when it can be
  std::uint64_t seed = 1;
};

/// Everything the game needs, over a world built from the scene (a RenderScene's,
/// so a renderer has its stage).
struct DemoGame {
  RenderScene scene;  ///< world, stage, camera, humans, balls
  std::unique_ptr<Simulation> sim;
  double half_x = 4, half_z = 4;
};

/// The game, ready to step. Throws when the scene has not two humans and a ball.
DemoGame make_demo_game(const DemoGameOptions& o);

}  // namespace simhuman::app
