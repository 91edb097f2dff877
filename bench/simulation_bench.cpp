// The whole step of a simulation through the facade: N shipped humans (men and
// women) walking to random points in the room (the steering, walk, posing,
// skeleton, measure and physics plugins, every system of a step), on 1 or more
// threads. Compare the thread counts as a ratio within one run: the machine is shared.
//
//   BM_SimulationStep/<humans>/<threads>   wall-clock time per fixed step, and steps_per_s
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "app/sim/simulation.hpp"
#include "components/steering.hpp"
#include "ecs/resources.hpp"

using namespace simhuman;

namespace {

void BM_SimulationStep(benchmark::State& state) {
  const int humans = static_cast<int>(state.range(0));
  SimulationOptions o;
  o.threads = static_cast<unsigned>(state.range(1));
  o.room_half_x = o.room_half_z = 2.0 + std::sqrt(static_cast<double>(humans));
  Simulation sim(o);
  const std::filesystem::path data = SIMHUMAN_BENCH_DATA_DIR;
  ecs::Rng rng(7);
  const auto half = static_cast<float>(o.room_half_x - 1.0);
  std::vector<ecs::Entity> people;
  for (int i = 0; i < humans; ++i) {
    const glm::vec3 at(static_cast<float>(rng.uniform(-half, half)), 0, static_cast<float>(rng.uniform(-half, half)));
    people.push_back(
        sim.add_human(data / (i % 2 ? "woman.dat" : "man.dat"), at, static_cast<float>(rng.uniform(0, 6.28))));
  }
  auto send_on = [&] {
    for (ecs::Entity p : people)
      if (!sim.world().has<Destination>(p))
        sim.go_to(p, {static_cast<float>(rng.uniform(-half, half)), 0, static_cast<float>(rng.uniform(-half, half))});
  };
  send_on();
  sim.step(1.0);  // everyone under way
  int steps = 0;
  for (auto _ : state) {
    sim.step(1.0 / 60);
    if (++steps % 60 == 0) send_on();
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                     benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_SimulationStep)
    ->ArgsProduct({{20, 200}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(2.0);
