// Physics benchmark: balls in a 20 x 20 m room with 100 standing humans (the
// generated man; 19 segment cylinders each). The figure is ns per ball per step;
// with the broad phase it stays flat as balls grow (time ~ balls, not balls x limbs).
#include <benchmark/benchmark.h>

#include "components/body_asset.hpp"
#include "io/bodygen.hpp"
#include "systems/physics.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {

void BM_Physics_Balls(benchmark::State& st) {
  const auto balls = st.range(0);
  World w;
  systems::add_room(w, 10, 10);
  static const auto body = make_body_asset(io::generate_body(io::BodyParams{}));
  for (int i = 0; i < 100; ++i)
    systems::spawn_person(w, body,
                          RootTransform{{-9 + 1.8f * float(i % 10), 0, -9 + 1.8f * float(i / 10)}, 0.3f * float(i)});
  systems::attach_skeletons(w);
  systems::update_skeletons(w);
  Rng rng(3);
  for (std::int64_t i = 0; i < balls; ++i)
    systems::spawn_ball(w, RigidBall{}, {rng.uniform(-9.5, 9.5), rng.uniform(0.2, 2.8), rng.uniform(-9.5, 9.5)},
                        {rng.normal(0, 4), rng.normal(0, 4), rng.normal(0, 4)});
  ThreadPool pool(1);  // one core: the figure is the work, not the parallelism
  systems::step_physics(w, 1.0 / 60, &pool);
  for (auto _ : st) systems::step_physics(w, 1.0 / 60, &pool);
  st.SetItemsProcessed(st.iterations() * balls);
  st.counters["limb_contacts"] = static_cast<double>(w.resource<systems::PhysicsStats>().limb_contacts);
}
BENCHMARK(BM_Physics_Balls)->Arg(1000)->Arg(2000)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace
