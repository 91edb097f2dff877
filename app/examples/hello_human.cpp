// A program embedding one simulated human through the facade (app/sim/simulation.hpp),
// the dissertation's Table 6.1 grown up: load a human, walk, turn on the planted
// foot, step sideways, stop, look at and reach for a point, and step the world.
//
//   hello_human [DATA_DIR]     (default: the source tree's data/)
//
// It prints where the human went and exits non-zero if it did not do what it was
// told, so the test suite runs it as a check of the facade.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "app/sim/simulation.hpp"
#include "systems/walk.hpp"

int main(int argc, char** argv) try {
  const std::filesystem::path data = argc > 1 ? argv[1] : SIMHUMAN_EXAMPLE_DATA_DIR;
  simhuman::Simulation sim;  // the 8 m x 8 m room, gravity, every system
  const simhuman::ecs::Entity man = sim.add_human(data / "man.dat", {0.0f, 0.0f, -2.5f});

  sim.walk(man);  // initWalk()
  sim.step(3.0);
  const glm::vec3 walked = sim.position(man);
  std::printf("walked 3 s: at (%.2f, %.2f) m, %s\n", walked.x, walked.z,
              simhuman::systems::walk_state_name(sim.walk_state(man)));
  sim.turn(man, glm::radians(90.0f));  // initRotation(90): on the planted foot, at the next footfall
  sim.step(2.0);
  sim.stop(man);  // stopWalk()
  sim.step(1.5);
  const glm::vec3 stopped = sim.position(man);
  std::printf("turned left and stopped: at (%.2f, %.2f) m, heading %.1f deg\n", stopped.x, stopped.z,
              glm::degrees(sim.heading(man)));
  sim.step_sideways(man, simhuman::Side::left);
  sim.step(1.0);
  sim.stop(man);
  sim.step(1.0);

  // Reach for a point in front of the right shoulder, looking at it.
  const float h = sim.heading(man);
  const glm::vec3 p = sim.position(man);
  const glm::vec3 target = p + glm::vec3(std::sin(h), 0, std::cos(h)) * 0.35f +
                           glm::vec3(-0.2f * std::cos(h), 1.2f, 0.2f * std::sin(h));
  sim.look_at(man, target);
  sim.reach(man, target, simhuman::Side::right);
  sim.step(2.0);
  const float miss = glm::length(sim.hand_position(man, simhuman::Side::right) - target);
  std::printf("reached for (%.2f, %.2f, %.2f): the palm is %.1f cm away\n", target.x, target.y, target.z, 100 * miss);

  const bool ok = glm::length(walked - glm::vec3(0, 0, -2.5f)) > 2.0f &&
                  std::abs(sim.heading(man) - glm::radians(90.0f)) < 0.05f && miss < 0.03f;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "hello_human: %s\n", e.what());
  return 2;
}
