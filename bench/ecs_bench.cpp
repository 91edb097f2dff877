// ECS core benchmarks (Google Benchmark). Figures are ns per entity (the summary at
// the end of the output); compare ECS against the plain-array floor measured in
// the same run, since this 2-core machine is shared and noisy.
//
//   make bench                    # the five headline figures
//   build/bench/simhuman-bench    # everything, including the reference variants
#include <benchmark/benchmark.h>

#include <malloc.h>

#include <vector>

#include "components/motion.hpp"
#include "ecs/memory.hpp"
#include "ecs/world.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {

constexpr float kDt = 1.0f / 60.0f;

// The summary printed by bench/main.cpp divides CPU time by the argument (n).
void per_entity(benchmark::State& st, std::int64_t n) { st.SetItemsProcessed(st.iterations() * n); }

void fill(World& w, std::int64_t n, bool every_other_velocity = false) {
  for (std::int64_t i = 0; i < n; ++i) {
    const Entity e = w.create();
    w.add<Position>(e, float(i), 0.f, 0.f);
    if (!every_other_velocity || i % 2 == 0) w.add<Velocity>(e, 1.f, 2.f, 3.f);
  }
}

// Position += Velocity * dt through a query, over a world filled by fill().
void iterate(benchmark::State& st, bool grouped, bool half) {
  const auto n = st.range(0);
  World w;
  if (grouped) w.group<Position, Velocity>();
  fill(w, n, half);
  for (auto _ : st) {
    w.each<Position, const Velocity>([](Position& p, const Velocity& v) {
      p.x += v.x * kDt;
      p.y += v.y * kDt;
      p.z += v.z * kDt;
    });
    benchmark::ClobberMemory();
  }
  per_entity(st, n);
}

// Backed by an owning group: the fast path.
void BM_EcsIterate_PosVel(benchmark::State& st) { iterate(st, true, false); }
BENCHMARK(BM_EcsIterate_PosVel)->Arg(1 << 20);

// Without a group: walk one storage, look the other up per entity.
void BM_EcsIterate_PosVel_NoGroup(benchmark::State& st) { iterate(st, false, false); }
BENCHMARK(BM_EcsIterate_PosVel_NoGroup)->Arg(1 << 20);

// Half the entities have a Velocity; the figure is per entity in the world.
void BM_EcsIterate_PosVel_Half(benchmark::State& st) { iterate(st, true, true); }
BENCHMARK(BM_EcsIterate_PosVel_Half)->Arg(1 << 20);

void BM_EcsIterate_PosVel_Half_NoGroup(benchmark::State& st) { iterate(st, false, true); }
BENCHMARK(BM_EcsIterate_PosVel_Half_NoGroup)->Arg(1 << 20);

// The floor: two plain vectors (64-byte aligned like the storages' arrays, so the
// comparison is of the loop, not of where the allocator happened to put the data).
void BM_PlainArrays_PosVel(benchmark::State& st) {
  const auto n = static_cast<std::size_t>(st.range(0));
  std::vector<Position, StorageAllocator<Position>> pos(n);
  std::vector<Velocity, StorageAllocator<Velocity>> vel(n, Velocity{1, 2, 3});
  for (std::size_t i = 0; i < n; ++i) pos[i].x = float(i);
  for (auto _ : st) {
    Position* p = pos.data();
    const Velocity* v = vel.data();
    for (std::size_t i = 0; i < n; ++i) {
      p[i].x += v[i].x * kDt;
      p[i].y += v[i].y * kDt;
      p[i].z += v[i].z * kDt;
    }
    benchmark::ClobberMemory();
  }
  per_entity(st, st.range(0));
}
BENCHMARK(BM_PlainArrays_PosVel)->Arg(1 << 20);

// Creating n entities with two components each into a fresh world. `cold` empties
// the block cache first, so every page is faulted in fresh (the cost a process pays
// once, at start-up); otherwise memory given back by the previous round is reused,
// as in a long-running simulation.
void create(benchmark::State& st, bool grouped, bool cold) {
  const auto n = st.range(0);
  for (auto _ : st) {
    st.PauseTiming();
    if (cold) {
      // Empty the block cache and make glibc hand its free heap back too, so the
      // next round really faults its pages in.
      memory::release_cached_blocks();
      malloc_trim(0);
    }
    auto w = std::make_unique<World>();
    if (grouped) w->group<Position, Velocity>();
    st.ResumeTiming();
    for (std::int64_t i = 0; i < n; ++i) w->create(Position{float(i), 0, 0}, Velocity{1, 2, 3});
    benchmark::DoNotOptimize(w->size());
    st.PauseTiming();
    w.reset();
    st.ResumeTiming();
  }
  per_entity(st, n);
}

void BM_EcsCreate_PosVel(benchmark::State& st) { create(st, false, false); }
BENCHMARK(BM_EcsCreate_PosVel)->Arg(1 << 20)->Unit(benchmark::kMillisecond);

void BM_EcsCreate_PosVel_ColdMemory(benchmark::State& st) { create(st, false, true); }
BENCHMARK(BM_EcsCreate_PosVel_ColdMemory)->Arg(1 << 20)->Unit(benchmark::kMillisecond);

// With the owning group declared first (creation pays for packing).
void BM_EcsCreate_PosVel_Grouped(benchmark::State& st) { create(st, true, false); }
BENCHMARK(BM_EcsCreate_PosVel_Grouped)->Arg(1 << 20)->Unit(benchmark::kMillisecond);

// Destroying entities that have two components each.
void BM_EcsDestroy(benchmark::State& st) {
  const auto n = st.range(0);
  std::vector<Entity> es(static_cast<std::size_t>(n));
  for (auto _ : st) {
    st.PauseTiming();
    auto w = std::make_unique<World>();
    for (std::int64_t i = 0; i < n; ++i) es[i] = w->create(Position{float(i), 0, 0}, Velocity{1, 2, 3});
    st.ResumeTiming();
    for (Entity e : es) w->destroy(e);
    benchmark::DoNotOptimize(w->size());
    st.PauseTiming();
    w.reset();
    st.ResumeTiming();
  }
  per_entity(st, n);
}
BENCHMARK(BM_EcsDestroy)->Arg(1 << 20)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// Many small trees (humans of 20 joints; the argument counts entities): rebuilding
// the parents-first order after a change; ns per entity in the hierarchy.
void BM_HierarchyOrder_Rebuild(benchmark::State& st) {
  const auto trees = st.range(0) / 20;
  World w;
  std::vector<Entity> roots;
  for (std::int64_t t = 0; t < trees; ++t) {
    const Entity root = w.create();
    roots.push_back(root);
    Entity prev = root;
    for (int j = 0; j < 19; ++j) {
      const Entity e = w.create(Position{});
      w.set_parent(e, j % 4 == 0 ? root : prev);
      prev = e;
    }
  }
  std::size_t k = 0;
  for (auto _ : st) {
    // Reparent one joint to invalidate the cache, then rebuild.
    const Entity r = roots[k++ % roots.size()];
    const Entity c = w.children(r).back();
    w.set_parent(c, null_entity);
    w.set_parent(c, r);
    benchmark::DoNotOptimize(w.hierarchy_order().data());
  }
  per_entity(st, trees * 20);
}
BENCHMARK(BM_HierarchyOrder_Rebuild)->Arg(200000)->Unit(benchmark::kMicrosecond);  // 10,000 humans

}  // namespace
