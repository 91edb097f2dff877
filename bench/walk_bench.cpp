// Walk state machine benchmark: one fixed step of walk_system (state machine, walk
// key interpolation, root motion from the planted foot's forward kinematics, joint
// writes) over many walking shipped men, without the skeleton system.
//
//   BM_WalkSystem/<walkers>   counter ns_per_walker (per tick); the walkers are
//                             spread over the cycle, a quarter of them turning
#include <benchmark/benchmark.h>

#include <map>
#include <string>

#include "bench/body_fixture.hpp"
#include "io/bodygen.hpp"
#include "systems/spawn.hpp"
#include "systems/walk.hpp"

using namespace simhuman;

namespace {

std::shared_ptr<const GaitAsset> shipped_gait() {
  static const std::shared_ptr<const GaitAsset> gait = [] {
    std::map<std::string, Posture> p;
    for (Posture& q : io::keyframe_postures()) p[q.name] = q;
    return systems::make_gait(bench::shipped_man()->model, p["rest"], p["walk1"], p["walk2"], p["side1"], p["side2"]);
  }();
  return gait;
}

void BM_WalkSystem(benchmark::State& state) {
  const int walkers = static_cast<int>(state.range(0));
  ecs::World w;
  auto& time = w.emplace_resource<ecs::Time>();
  time.dt = 1.0 / 60;
  for (int i = 0; i < walkers; ++i) {
    const ecs::Entity p = systems::spawn_person(w, bench::shipped_man(),
                                                RootTransform{{2.0f * (i % 100), 0, 2.0f * (i / 100)}, 0});
    systems::attach_walker(w, p, shipped_gait(), 1.75f);
    systems::walk(w, p, WalkCommand::forward);
    if (i % 4 == 0) systems::turn_by(w, p, 100.0f);  // keeps turning: rotate states throughout
  }
  auto& footfalls = w.emplace_resource<ecs::Events<Footfall>>();
  auto tick = [&] {
    systems::walk_system(ecs::Query<Walker, RootTransform, const Person>(w, nullptr), ecs::Query<Joint>(w, nullptr),
                         ecs::Res<const ecs::Time>(time), ecs::EventWriter<Footfall>(footfalls));
    footfalls.update();
  };
  // Spread the walkers over the cycle: some ticks each, differing by person.
  for (int i = 0; i < 45; ++i) tick();
  for (auto _ : state) {
    tick();
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_walker"] = benchmark::Counter(walkers, benchmark::Counter::kIsIterationInvariantRate |
                                                                    benchmark::Counter::kInvert);
}
BENCHMARK(BM_WalkSystem)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);

}  // namespace
