// `simhuman stress`: the ECS on a crowd-sized load (a scaling and determinism check:
// crowds of full humans are `simhuman crowd`): people (points walking at gait speed with
// a wandering heading) and balls falling and bouncing in the dissertation's room,
// scheduled over a thread pool with a fixed simulation step. It prints what the
// scene did, a top-down map of the room, per-system timings, and proves the run is
// deterministic by replaying it on one thread and comparing world hashes.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "app/command.hpp"
#include "components/motion.hpp"
#include "ecs/scheduler.hpp"
#include "systems/integrate.hpp"

namespace {

using namespace simhuman;
using namespace simhuman::ecs;

struct DemoOptions {
  int people = 2000;
  int balls = 200;
  double seconds = 10;
  unsigned threads = 0;
  std::uint64_t seed = 1;
  bool verify = true;
  bool timings = true;
};

/// A walking person reduced to a point: heading (radians about +Y, 0 = +Z) and
/// speed (m/s). The heading drifts by a per-person random walk.
struct Wander {
  float heading = 0;
  float speed = 1.4f;     ///< preferred walking speed, m/s (adult figure, docs/anthropometry.md §5)
  std::uint32_t rng = 1;  ///< per-person xorshift state, so people turn independently in parallel
};
/// A ball: radius (m) and coefficient of restitution.
struct Ball {
  float radius = 0.11f;
  float restitution = 0.75f;
};
/// The room (metres): floor at y = 0, walls at x = ±half_x and z = ±half_z.
struct Room {
  float half_x = 10, half_z = 10, height = 3;
};
/// Counted from the RoomHit events.
struct DemoStats {
  std::uint64_t wall_hits = 0;
  std::uint64_t floor_bounces = 0;
};
/// Sent when a walker or a ball meets a wall, or a ball bounces off the floor.
struct RoomHit {
  Entity who;
  bool floor = false;  ///< a ball's floor bounce (else a wall)
};

float next_unit(std::uint32_t& s) {  // xorshift32 -> [-1, 1)
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return static_cast<float>(s >> 8) * (2.0f / 16777216.0f) - 1.0f;
}

void build_schedule(Scheduler& s, World& w) {
  s.add_event<RoomHit>(w);
  // People turn a little each step and walk along their heading.
  s.add("wander", Stage::FixedUpdate, [](Query<Velocity, Wander> q, Res<const Time> t) {
    const float dt = static_cast<float>(t->dt);
    q.par_each([dt](Velocity& v, Wander& w) {
      w.heading += 1.5f * dt * next_unit(w.rng) * 4.0f;
      v.x = w.speed * std::sin(w.heading);
      v.z = w.speed * std::cos(w.heading);
      v.y = 0;
    });
  });
  s.add("gravity", Stage::FixedUpdate, [](Query<Velocity, const Ball> q, Res<const Time> t) {
     const float dt = static_cast<float>(t->dt);
     q.par_each([dt](Velocity& v, const Ball&) { v.y -= 9.81f * dt; });
   }).after("wander");
  s.add("integrate", Stage::FixedUpdate, systems::integrate_positions_system).after("gravity");
  // Walls turn people around and reflect balls; the floor bounces balls.
  s.add("collide_room", Stage::FixedUpdate,
        [](Query<Position, Velocity, Opt<const Ball>> q, Res<const Room> room, EventWriter<RoomHit> hits) {
          q.each([&](Entity e, Position& p, Velocity& v, const Ball* ball) {
            const float r = ball ? ball->radius : 0.25f;
            auto wall = [&](float& x, float& vx, float half) {
              if (x > half - r && vx > 0) {
                x = half - r;
                vx = -vx;
                hits.send({e, false});
              } else if (x < -half + r && vx < 0) {
                x = -half + r;
                vx = -vx;
                hits.send({e, false});
              }
            };
            wall(p.x, v.x, room->half_x);
            wall(p.z, v.z, room->half_z);
            if (ball && p.y < ball->radius && v.y < 0) {
              p.y = ball->radius;
              // Count real bounces, not the resting contact of a ball that has settled.
              if (v.y < -0.5f) hits.send({e, true});
              v.y = -v.y * ball->restitution;
            }
          });
        })
      .after("integrate");
  s.add("count_hits", Stage::FixedUpdate, [](EventReader<RoomHit> hits, Res<DemoStats> stats) {
     hits.each([&](const RoomHit& h) { ++(h.floor ? stats->floor_bounces : stats->wall_hits); });
   }).after("collide_room");
  // Keep walkers facing where the walls sent them.
  s.add("face_velocity", Stage::FixedUpdate, [](Query<Wander, const Velocity> q) {
     q.par_each([](Wander& w, const Velocity& v) {
       if (v.x * v.x + v.z * v.z > 1e-6f) w.heading = std::atan2(v.x, v.z);
     });
   }).after("collide_room");
}

void populate(World& w, const DemoOptions& o) {
  w.emplace_resource<Room>();
  w.emplace_resource<DemoStats>();
  Rng& rng = w.emplace_resource<Rng>(o.seed);
  const Room& room = w.resource<Room>();
  w.group<Position, Velocity>();
  for (int i = 0; i < o.people; ++i) {
    const Entity e = w.create(Position{float(rng.uniform(-room.half_x + 0.5, room.half_x - 0.5)), 0.f,
                                       float(rng.uniform(-room.half_z + 0.5, room.half_z - 0.5))},
                              Velocity{});
    // Walking speed: mean 1.4 m/s, sd 0.2 m/s, clamped to a plausible range.
    const float speed = static_cast<float>(std::clamp(rng.normal(1.4, 0.2), 0.8, 2.0));
    w.add<Wander>(e, float(rng.uniform(0, 6.2831853)), speed, rng.next_u32() | 1u);
  }
  for (int i = 0; i < o.balls; ++i) {
    w.create(Position{float(rng.uniform(-5, 5)), float(rng.uniform(1, room.height)), float(rng.uniform(-5, 5))},
             Velocity{float(rng.normal(0, 2)), float(rng.uniform(0, 3)), float(rng.normal(0, 2))}, Ball{});
  }
}

struct RunResult {
  std::uint64_t hash = 0;
  double wall_seconds = 0;
  std::uint64_t steps = 0;
};

RunResult run(const DemoOptions& o, unsigned threads, bool print) {
  Scheduler sched({.threads = threads, .fixed_dt = 1.0 / 60});
  World w;
  build_schedule(sched, w);
  populate(w, o);
  sched.build();
  const auto t0 = std::chrono::steady_clock::now();
  // A fixed 1/30 s frame: two simulation steps a frame, as a 30 Hz display would drive it.
  const int frames = static_cast<int>(std::lround(o.seconds * 30));
  for (int f = 0; f < frames; ++f) sched.frame(w, 1.0 / 30);
  RunResult r;
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.steps = w.resource<Time>().fixed_tick;
  r.hash = w.hash<Position, Velocity, Wander>();
  if (!print) return r;

  const Room& room = w.resource<Room>();
  const DemoStats& st = w.resource<DemoStats>();
  std::printf("simulated %.1f s (%llu steps of 1/60 s) of %d people and %d balls in a %.0f x %.0f m room\n",
              w.resource<Time>().sim_time, static_cast<unsigned long long>(r.steps), o.people, o.balls, 2 * room.half_x,
              2 * room.half_z);
  std::printf("wall contacts: %llu, ball bounces on the floor (impact > 0.5 m/s): %llu\n",
              static_cast<unsigned long long>(st.wall_hits), static_cast<unsigned long long>(st.floor_bounces));
  std::printf("wall-clock %.3f s on %u thread(s): %.1f x real time\n", r.wall_seconds, sched.pool().size(),
              w.resource<Time>().sim_time / std::max(r.wall_seconds, 1e-9));
  // Top-down map: people density ('.', ':', '*', '#'), balls 'o'.
  constexpr int W = 40, H = 20;
  int people[H][W] = {}, balls[H][W] = {};
  w.each<const Position>([&](Entity e, const Position& p) {
    const int cx = std::clamp(int((p.x + room.half_x) / (2 * room.half_x) * W), 0, W - 1);
    const int cz = std::clamp(int((p.z + room.half_z) / (2 * room.half_z) * H), 0, H - 1);
    (w.has<Ball>(e) ? balls : people)[cz][cx]++;
  });
  std::printf("+%s+\n", std::string(W, '-').c_str());
  for (int z = 0; z < H; ++z) {
    std::string line;
    for (int x = 0; x < W; ++x) {
      const int n = people[z][x];
      line += balls[z][x] ? 'o' : n == 0 ? ' ' : n < 3 ? '.' : n < 6 ? ':' : n < 10 ? '*' : '#';
    }
    std::printf("|%s|\n", line.c_str());
  }
  std::printf("+%s+\n", std::string(W, '-').c_str());
  for (const Ambiguity& a : sched.ambiguities())
    std::printf("schedule note: '%s' and '%s' conflict without an order; run in registration order\n", a.first.c_str(),
                a.second.c_str());
  if (o.timings) {
    std::printf("per-system timings (%zu ordering ambiguities):\n", sched.ambiguities().size());
    sched.print_timings(std::cout);
  }
  std::printf("world hash: %016llx\n", static_cast<unsigned long long>(r.hash));
  return r;
}

void setup(CLI::App& root) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = root.add_subcommand(
      "stress",
      "A headless ECS crowd of point walkers and balls in a room, replayed on one thread to prove determinism");
  cmd->add_option("--people", o->people, "Number of walking people")->check(CLI::Range(0, 10'000'000));
  cmd->add_option("--balls", o->balls, "Number of bouncing balls")->check(CLI::Range(0, 10'000'000));
  cmd->add_option("--seconds", o->seconds, "Simulated seconds")->check(simhuman::app::FiniteRange(0.0, 3600.0));
  cmd->add_option("--threads", o->threads, "Worker threads including the main one (0: all cores)")
      ->check(CLI::Range(0u, 256u));
  cmd->add_option("--seed", o->seed, "Random seed for the scene");
  cmd->add_flag("!--no-verify", o->verify, "Skip the one-thread replay that checks determinism");
  cmd->add_flag("!--no-timings", o->timings, "Do not print per-system timings");
  cmd->callback([o] {
    const RunResult main = run(*o, o->threads, true);
    if (!o->verify) return;
    const RunResult replay = run(*o, 1, false);
    const bool same = replay.hash == main.hash;
    std::printf("one-thread replay hash: %016llx -> %s\n", static_cast<unsigned long long>(replay.hash),
                same ? "identical, the run is deterministic" : "DIFFERENT");
    if (!same) throw std::runtime_error("the multi-threaded run and the one-thread replay differ");
  });
}

const simhuman::app::RegisterCommand registered{"stress", setup};

}  // namespace
