// `simhuman crowd SCENE`: a crowd scene (data/scenes/crowd/*.json, the evacuation)
// run headless: full humans spawned from the plan's regions walk to their goals on
// the navigation mesh, avoid each other and leave by the exits. Prints progress on
// the terminal, then what the crowd did — evacuation time, people and flow per
// exit, travel times, overlaps, walls entered, foot skate, the measuring areas —
// and the per-system cost of a tick; --json prints the same as JSON, --verify
// replays the run on one thread and compares the world hashes. --video FILE films
// the run while it simulates (headless, EGL; app/crowd_view.hpp): the Trace camera on
// person --follow N (default: the scene's crowd.camera_follow; none: an overview of
// the plan), a frame every 1/fps simulated seconds piped to ffmpeg, for
// --video-seconds (default: the whole run); the report follows as usual.
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "app/command.hpp"
#include "app/crowd_view.hpp"
#include "io/scene.hpp"
#include "systems/crowd/distributed.hpp"
#include "systems/crowd/plots.hpp"
#include "systems/crowd/run.hpp"
#include "systems/render/context.hpp"
#ifdef SIMHUMAN_WITH_MPI
#include "systems/crowd/mpi/mpi_comm.hpp"
#endif

namespace {

using namespace simhuman;
using nlohmann::json;

struct CrowdOptions {
  std::string scene;
  double seconds = 600;
  unsigned threads = 0;
  long long seed = -1;
  bool json = false;
  bool verify = false;
  bool points = false;
  std::string plots;
  std::string video;
  int width = 640, height = 360;
  double fps = 25;
  int follow = -1;
  double video_seconds = 0;
  double mpi_timeout = 120;
  double rebalance_s = 10;
  std::string checkpoint, resume;
  double checkpoint_every = 0;
};

// Periodic checkpoints (--checkpoint FILE --checkpoint-every S) and the last one
// written, for the message when a run fails.
struct Checkpoints {
  const CrowdOptions& o;
  double next = 0;
  double last_time = -1;
  Checkpoints(const CrowdOptions& opt, double start) : o(opt), next(start + opt.checkpoint_every) {}
  bool due(double t) const { return !o.checkpoint.empty() && o.checkpoint_every > 0 && t >= next - 1e-9; }
  void written(double t, bool lead) {
    last_time = t;
    while (o.checkpoint_every > 0 && next <= t + 1e-9) next += o.checkpoint_every;
    if (lead) std::fprintf(stderr, "\ncrowd: checkpoint %s at t = %.1f s\n", o.checkpoint.c_str(), t);
  }
  std::string describe() const {
    if (last_time < 0) return "no checkpoint written";
    char b[64];
    std::snprintf(b, sizeof b, " at t = %.1f s", last_time);
    return "last checkpoint " + o.checkpoint + b;
  }
};

app::CrowdVideoOptions video_options(const CrowdOptions& o) {
  app::CrowdVideoOptions vo;
  vo.file = o.video;
  vo.width = o.width;
  vo.height = o.height;
  vo.fps = o.fps;
  vo.follow = o.follow;
  vo.seconds = o.video_seconds > 0 ? std::min(o.video_seconds, o.seconds) : o.seconds;
  return vo;
}

// The main run's ticks with the video filmed after each; the same ticks as
// CrowdRun::run_for, so the crowd does what it does without a video.
void run_filmed(crowd::CrowdRun& r, const io::Scene& scene, const CrowdOptions& o,
                const std::function<void(double, std::size_t)>& progress) {
  render::HeadlessContext gl;
  render::Renderer renderer;
  app::CrowdVideo video(r, scene, renderer, video_options(o));
  const double dt = r.app().scheduler().options().fixed_dt;
  const auto ticks = static_cast<long>(std::llround(o.seconds / dt));
  const long per_second = std::max(1L, std::lround(1.0 / dt));
  // The video's bar while it films, then the crowd's own progress line.
  for (long i = 0; i < ticks; ++i) {
    r.step();
    video.after_tick();
    if (video.done() && (i + 1) % per_second == 0) progress(r.time(), r.remaining());
    if (r.moving() == 0) break;
  }
  const int frames = video.finish();
  std::printf("%s: %d frames at %g fps, %dx%d (%s)\n", o.video.c_str(), frames, o.fps, o.width, o.height,
              gl.description().c_str());
}

struct Outcome {  // NOLINT(bugprone-exception-escape): clang-tidy 14 cannot see that json's move is noexcept
  json report;
  std::vector<std::string> plots;
  std::uint64_t hash = 0;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

json area_report(const FloorPlan& plan, const crowd::CrowdStats& st) {
  json out = json::array();
  for (std::size_t a = 0; a < plan.areas.size(); ++a) {
    double density = 0, speed = 0;
    std::size_t n = 0, occupied = 0;
    if (a < st.areas.size())
      for (const crowd::AreaSample& s : st.areas[a]) {
        ++n;
        density += s.density;
        if (s.people) {
          ++occupied;
          speed += s.speed;
        }
      }
    out.push_back({{"name", plan.areas[a].name},
                   {"density_per_m2", n ? density / static_cast<double>(n) : 0.0},
                   {"speed_m_s", occupied ? speed / static_cast<double>(occupied) : 0.0},
                   {"samples", n}});
  }
  return out;
}

std::string hex(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// What a run knows beyond its statistics.
struct RunFacts {
  std::size_t humans = 0, still_inside = 0;
  double seconds = 0, build_s = 0, run_s = 0;
  unsigned threads = 1;
  json ms = json::object();
  std::uint64_t world_hash = 0, people_hash = 0;
  std::vector<std::string> warnings, plots;
};

json make_report(const io::Scene& scene, const CrowdOptions& o, const FloorPlan& plan, const crowd::CrowdStats& st,
                 const RunFacts& f) {
  json exits = json::array();
  double evacuation = 0;
  for (std::size_t k = 0; k < plan.exits.size(); ++k) {
    const crowd::ExitCount c = k < st.exits.size() ? st.exits[k] : crowd::ExitCount{};
    const double span = c.count > 1 ? c.last - c.first : 0.0;
    const double flow = span > 0 ? static_cast<double>(c.count - 1) / span : 0.0;
    const double width = plan.exits[k].width();
    exits.push_back({{"name", plan.exits[k].name},
                     {"count", c.count},
                     {"width_m", width},
                     {"first_s", c.first},
                     {"last_s", c.last},
                     {"flow_per_s", flow},
                     {"flow_per_m_s", width > 0 ? flow / width : 0.0}});
    evacuation = std::max(evacuation, c.last);
  }
  double travel_max = 0;
  for (double t : st.travel_times) travel_max = std::max(travel_max, t);
  json report = {{"scene", scene.file.string()},
                 {"humans", f.humans},
                 {"locomotion",
                  o.points ? "points"
                           : (scene.crowd.locomotion == io::SceneCrowd::Locomotion::walker ? "walker" : "kinematic")},
                 {"threads", f.threads},
                 {"seconds", f.seconds},
                 {"left", st.left},
                 {"arrived", st.arrived + st.left},
                 {"stayed", st.arrived},
                 {"still_inside", f.still_inside},
                 {"evacuation_time_s", st.left ? evacuation : 0.0},
                 {"travel_time_s", {{"mean", mean(st.travel_times)}, {"max", travel_max}}},
                 {"exits", exits},
                 {"lines", json::array()},
                 {"overlaps", {{"deeper_than_1cm", st.overlaps_deeper_than_1cm}, {"max_depth_m", st.max_overlap}}},
                 {"inside_walls", st.inside_walls},
                 {"max_wall_depth_m", st.max_wall_depth},
                 {"max_foot_skate_m", st.max_foot_skate},
                 {"areas", area_report(plan, st)},
                 {"world_hash", hex(f.world_hash)},
                 {"people_hash", hex(f.people_hash)},
                 {"ms_per_tick", f.ms},
                 {"build_s", f.build_s},
                 {"run_s", f.run_s},
                 {"warnings", f.warnings},
                 {"plots", f.plots}};
  for (std::size_t l = 0; l < plan.lines.size(); ++l)
    report["lines"].push_back(
        {{"name", plan.lines[l].name}, {"crossings", l < st.line_crossings.size() ? st.line_crossings[l] : 0u}});
  return report;
}

// The per-system mean cost of a tick, ms, and their total.
json tick_costs(ecs::Scheduler& s) {
  json ms = json::object();
  double total_us = 0;
  for (const std::string& name : s.systems()) {
    const double us = s.stats(name).mean_us();
    if (us <= 0) continue;
    ms[name] = us / 1000.0;
    total_us += us;
  }
  ms["total"] = total_us / 1000.0;
  return ms;
}

Outcome run(const io::Scene& scene, const CrowdOptions& o, unsigned threads, bool show_progress) {
  crowd::CrowdRunOptions ro;
  ro.threads = threads;
  if (o.seed >= 0) ro.seed = static_cast<std::uint64_t>(o.seed);
  if (o.points) ro.walkers = false;
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<crowd::Checkpoint> resume;
  if (!o.resume.empty()) resume = crowd::read_checkpoint(o.resume);
  ro.resume = resume ? &*resume : nullptr;
  crowd::CrowdRun r(scene, ro);
  Checkpoints ck(o, r.time());
  const bool main_run = threads == o.threads;  // not the --verify replay
  RunFacts f;
  f.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (show_progress)
    for (const std::string& w : r.warnings()) std::fprintf(stderr, "simhuman crowd: warning: %s\n", w.c_str());
  const bool tty = isatty(STDERR_FILENO) != 0;
  const std::size_t people = r.people().size();
  const auto t1 = std::chrono::steady_clock::now();
  const auto progress = [&](double t, std::size_t inside) {
    if (main_run && ck.due(t)) {
      crowd::write_checkpoint(o.checkpoint, r.checkpoint());
      ck.written(t, show_progress);
    }
    if (!show_progress) return;
    std::fprintf(stderr, "%scrowd: t = %6.1f s, %zu of %zu people still inside%s", tty ? "\r" : "", t, inside, people,
                 tty ? "" : "\n");
  };
  // --seconds is the run's end, counted from its start: a resumed run goes on to it.
  const double todo = std::max(0.0, o.seconds - r.time());
  if (!o.video.empty() && show_progress)
    run_filmed(r, scene, o, progress);
  else
    r.run_for(todo, progress);
  if (main_run && !o.checkpoint.empty()) {
    crowd::write_checkpoint(o.checkpoint, r.checkpoint());
    ck.written(r.time(), false);
  }
  f.run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  if (show_progress && tty) std::fprintf(stderr, "\n");

  crowd::CrowdStats st = r.stats();
  r.world().each<const FootSkate>(
      [&](const FootSkate& fs) { st.max_foot_skate = std::max(st.max_foot_skate, fs.max); });
  const FloorPlan& plan = *r.scene().plan;
  Outcome out;
  if (!o.plots.empty() && threads == o.threads) {  // the main run, not the replay
    const std::string title = scene.file.stem().string();
    for (const auto& p : crowd::write_crowd_plots(o.plots, plan, st, title)) out.plots.push_back(p.string());
  }
  out.hash = r.world_hash();
  f.humans = people;
  f.still_inside = r.remaining();
  f.seconds = r.time();
  f.threads = r.app().scheduler().pool().size();
  f.ms = tick_costs(r.app().scheduler());
  f.world_hash = out.hash;
  f.people_hash = crowd::people_hash(r.person_hashes(), r.stats());
  f.warnings = r.warnings();
  f.plots = out.plots;
  out.report = make_report(scene, o, plan, st, f);
  return out;
}

void print_text(const json& j) {
  std::printf("%s: %s humans (%s), %.1f s simulated on %s threads in %.1f s (built in %.1f s)\n",
              j["scene"].get<std::string>().c_str(), j["humans"].dump().c_str(),
              j["locomotion"].get<std::string>().c_str(), j["seconds"].get<double>(), j["threads"].dump().c_str(),
              j["run_s"].get<double>(), j["build_s"].get<double>());
  std::printf("out by the exits: %s, stayed at their goal: %s, still inside: %s; evacuation time %.1f s\n",
              j["left"].dump().c_str(), j["stayed"].dump().c_str(), j["still_inside"].dump().c_str(),
              j["evacuation_time_s"].get<double>());
  std::printf("travel time: mean %.1f s, max %.1f s\n", j["travel_time_s"]["mean"].get<double>(),
              j["travel_time_s"]["max"].get<double>());
  for (const json& e : j["exits"])
    std::printf("  exit %-12s %5s people, %.2f m wide, %.2f /s = %.2f /(m s)\n", e["name"].get<std::string>().c_str(),
                e["count"].dump().c_str(), e["width_m"].get<double>(), e["flow_per_s"].get<double>(),
                e["flow_per_m_s"].get<double>());
  for (const json& a : j["areas"])
    std::printf("  area %-12s mean density %.2f /m², mean speed %.2f m/s\n", a["name"].get<std::string>().c_str(),
                a["density_per_m2"].get<double>(), a["speed_m_s"].get<double>());
  for (const json& l : j["lines"])
    std::printf("  line %-12s %s crossings\n", l["name"].get<std::string>().c_str(), l["crossings"].dump().c_str());
  std::printf(
      "overlaps deeper than 1 cm: %s (deepest %.3f m); inside walls: %s (deepest %.3f m); foot skate max %.4f m\n",
      j["overlaps"]["deeper_than_1cm"].dump().c_str(), j["overlaps"]["max_depth_m"].get<double>(),
      j["inside_walls"].dump().c_str(), j["max_wall_depth_m"].get<double>(), j["max_foot_skate_m"].get<double>());
  std::printf("ms per tick: total %.3f", j["ms_per_tick"]["total"].get<double>());
  for (const auto& [k, v] : j["ms_per_tick"].items())
    if (k != "total") std::printf(", %s %.3f", k.c_str(), v.get<double>());
  std::printf("\nworld hash: %s, people hash: %s\n", j["world_hash"].get<std::string>().c_str(),
              j["people_hash"].get<std::string>().c_str());
  for (const json& p : j["plots"]) std::printf("plot: %s\n", p.get<std::string>().c_str());
  if (j.contains("deterministic"))
    std::printf("one-thread replay hash: %s -> %s\n", j["replay_hash"].get<std::string>().c_str(),
                j["deterministic"].get<bool>() ? "identical, the run is deterministic" : "DIFFERENT");
}

#ifdef SIMHUMAN_WITH_MPI
// When another process dies, mpirun ends this one with SIGTERM: it says so, with
// the last checkpoint, before it goes (the message is made ahead, as a signal
// handler may only write).
char g_terminated[512] = "";
extern "C" void on_terminate(int) {
  if (g_terminated[0] != 0) {
    const ssize_t n = write(STDERR_FILENO, g_terminated, std::strlen(g_terminated));
    (void)n;
  }
  std::_Exit(143);
}
void set_terminated_message(int rank, int size, const std::string& checkpoint) {
  std::snprintf(g_terminated, sizeof g_terminated,
                "simhuman crowd: process %d of %d: stopped by mpirun (another process died or failed; its number is "
                "in mpirun's message); %s\n",
                rank, size, checkpoint.c_str());
}

// For testing the fault handling (tests/mpi/faults.sh): SIMHUMAN_CROWD_FAULT=
// RANK:SECONDS:hang|exit makes process RANK hang, or exit without a word, once the
// run reaches SECONDS of simulated time.
struct Fault {
  double at = -1;
  bool hang = false;
  void maybe(double t) const {
    if (at < 0 || t < at) return;
    if (!hang) std::_Exit(9);
    while (true) std::this_thread::sleep_for(std::chrono::hours(1));
  }
};
Fault fault_for(int rank) {
  Fault f;
  const char* spec = std::getenv("SIMHUMAN_CROWD_FAULT");
  int r = -1;
  double at = 0;
  char what[8] = {};
  if (spec && std::sscanf(spec, "%d:%lf:%7s", &r, &at, what) == 3 && r == rank) {
    f.at = at;
    f.hang = std::string(what) == "hang";
  }
  return f;
}

// Filming a distributed crowd: process 0 draws a replica of the crowd
// (CrowdRun::show) from the poses every process sends it at each frame's time
// (every 1/fps simulated seconds, which every process's FrameClock agrees on).
class DistributedFilm {
 public:
  DistributedFilm(const io::Scene& scene, const CrowdOptions& o, crowd::DistributedCrowd& dc,
                  const crowd::CrowdRunOptions& run, bool lead)
      : o_(o), dc_(dc), lead_(lead), filming_(!o.video.empty()) {
    if (!filming_) return;
    const app::CrowdVideoOptions vo = video_options(o);
    clock_ = app::frame_clock(vo, dc.local().time());
    if (!lead) return;
    gl_ = std::make_unique<render::HeadlessContext>();
    renderer_ = std::make_unique<render::Renderer>();
    crowd::CrowdRunOptions ro = run;
    ro.threads = 1;
    ro.resume = nullptr;
    ro.select = [](std::span<const crowd::Placement>) { return std::vector<std::uint32_t>{}; };
    replica_ = std::make_unique<crowd::CrowdRun>(scene, ro);
    video_ = std::make_unique<app::CrowdVideo>(*replica_, scene, *renderer_, vo);
  }
  /// After every tick, on every process (a frame is a collective).
  void after_tick() {
    if (!filming_ || !clock_.due(dc_.local().time())) return;
    const std::vector<crowd::PersonPose> poses = dc_.gather_poses();
    if (lead_) {
      replica_->show(poses, dc_.local().world().resource<ecs::Time>().fixed_tick);
      video_->after_tick();
    }
    clock_.taken();
  }
  /// Whether the video's bar is on the terminal.
  bool busy() const { return video_ && !video_->done(); }
  void finish(int processes) {
    if (!video_) return;
    const int frames = video_->finish();
    std::fprintf(stderr, "\n%s: %d frames at %g fps, %dx%d, drawn by process 0 from the poses of %d processes (%s)\n",
                 o_.video.c_str(), frames, o_.fps, o_.width, o_.height, processes, gl_->description().c_str());
  }

 private:
  const CrowdOptions& o_;
  crowd::DistributedCrowd& dc_;
  bool lead_, filming_;
  app::FrameClock clock_;
  std::unique_ptr<render::HeadlessContext> gl_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<crowd::CrowdRun> replica_;
  std::unique_ptr<app::CrowdVideo> video_;
};

// The report of a distributed run: the statistics merged, each system's cost on
// the slowest process (the others wait for it), the distribution's counters. A
// collective; the report is process 0's (null on the others).
json distributed_report(const io::Scene& scene, const CrowdOptions& o, crowd::DistributedCrowd& dc, RunFacts f) {
  const std::size_t people = dc.local().placements().size();
  const crowd::CrowdStats st = dc.stats();
  const crowd::DistributedCounters c = dc.totals();
  f.people_hash = dc.people_hash();
  f.world_hash = f.people_hash;  // no world spans the processes: the people's hash stands for it
  f.still_inside = dc.remaining();
  const std::vector<std::uint64_t> per = dc.people_per_process();
  const std::vector<std::uint64_t> neighbours = dc.neighbours_per_process();
  // Each system's cost on the slowest process (the others wait for it).
  ecs::Scheduler& sched = dc.local().app().scheduler();
  std::vector<double> us;
  for (const std::string& name : sched.systems()) us.push_back(sched.stats(name).mean_us());
  dc.comm().max(us, "the systems' costs");
  if (dc.comm().rank() != 0) return nullptr;
  f.humans = people;
  f.seconds = dc.local().time();
  f.threads = sched.pool().size();
  double total = 0;
  std::size_t k = 0;
  for (const std::string& name : sched.systems()) {
    const double v = us[k++];
    if (v <= 0) continue;
    f.ms[name] = v / 1000.0;
    total += v;
  }
  const double ticks = static_cast<double>(std::max<std::uint64_t>(c.ticks, 1));
  // The halo exchange runs inside crowd.halo (already above); the migration after the tick.
  f.ms["halo"] = 1000.0 * c.halo_s / ticks;
  f.ms["migration"] = 1000.0 * c.migrate_s / ticks;
  f.ms["total"] = total / 1000.0 + 1000.0 * c.migrate_s / ticks;
  f.warnings = dc.local().warnings();
  if (!o.plots.empty())
    for (const auto& p : crowd::write_crowd_plots(o.plots, *dc.local().scene().plan, st, scene.file.stem().string()))
      f.plots.push_back(p.string());
  json report = make_report(scene, o, *dc.local().scene().plan, st, f);
  const crowd::Balance& b = dc.balance();
  json recuts = json::array();
  for (const auto& r : b.recuts) recuts.push_back({{"time_s", r[0]}, {"before", r[1]}, {"after", r[2]}});
  report["ranks"] = dc.comm().size();
  report["people_per_rank"] = per;
  report["neighbours_per_rank"] = neighbours;
  report["ghosts_per_step"] = static_cast<double>(c.ghosts) / ticks;
  report["bytes_per_step"] = static_cast<double>(c.halo_bytes + c.migration_bytes) / ticks;
  report["halo_bytes_per_step"] = static_cast<double>(c.halo_bytes) / ticks;
  report["bytes_per_ghost"] = sizeof(crowd::Ghost);
  report["halo_m"] = dc.halo();
  report["migrations"] = c.migrations;
  report["migration_bytes"] = c.migration_bytes;
  report["imbalance"] = {{"initial", b.initial}, {"worst", b.worst}, {"last", b.last}, {"recuts", recuts}};
  if (c.draw_gathers)
    report["draw_bytes_per_frame"] = static_cast<double>(c.draw_bytes) / static_cast<double>(c.draw_gathers);
  return report;
}

// `mpirun -np N simhuman crowd SCENE`: this process's share of the crowd
// (systems/crowd/distributed.hpp); process 0 prints the report of all of them.
void run_distributed(const io::Scene& scene, const CrowdOptions& o) {
  crowd::MpiComm comm(nullptr, nullptr, {.timeout_s = o.mpi_timeout});
  const bool lead = comm.rank() == 0;
  std::optional<Checkpoints> ck;
  set_terminated_message(comm.rank(), comm.size(), "no checkpoint written");
  std::signal(SIGTERM, on_terminate);
  try {
    crowd::DistributedOptions d;
    d.run.threads = o.threads;
    if (o.seed >= 0) d.run.seed = static_cast<std::uint64_t>(o.seed);
    if (o.points) d.run.walkers = false;
    d.rebalance_interval = o.rebalance_s;
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<crowd::Checkpoint> resume;
    if (!o.resume.empty()) resume = crowd::read_checkpoint(o.resume);
    d.resume = resume ? &*resume : nullptr;
    crowd::DistributedCrowd dc(scene, comm, d);
    ck.emplace(o, dc.local().time());
    RunFacts f;
    f.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (lead)
      for (const std::string& w : dc.local().warnings())
        std::fprintf(stderr, "simhuman crowd: warning: %s\n", w.c_str());
    const bool tty = isatty(STDERR_FILENO) != 0;
    const std::size_t people = dc.local().placements().size();
    const auto t1 = std::chrono::steady_clock::now();
    const Fault fault = fault_for(comm.rank());
    DistributedFilm film(scene, o, dc, d.run, lead);
    dc.run_for(
        std::max(0.0, o.seconds - dc.local().time()),
        [&](double t, std::size_t inside) {
          fault.maybe(t);
          if (ck->due(t)) {
            dc.save(o.checkpoint);
            ck->written(t, lead);
            set_terminated_message(comm.rank(), comm.size(), ck->describe());
          }
          if (lead && !film.busy())
            std::fprintf(stderr, "%scrowd: t = %6.1f s, %zu of %zu people still inside (%d processes)%s",
                         tty ? "\r" : "", t, inside, people, comm.size(), tty ? "" : "\n");
        },
        [&] { film.after_tick(); });
    film.finish(comm.size());
    f.run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    if (lead && tty) std::fprintf(stderr, "\n");
    if (!o.checkpoint.empty()) {
      dc.save(o.checkpoint);
      ck->written(dc.local().time(), false);
    }
    const json report = distributed_report(scene, o, dc, f);
    if (!lead) return;
    const crowd::Balance& b = dc.balance();
    if (o.json)
      std::cout << report.dump(2) << '\n';
    else {
      print_text(report);
      std::printf(
          "%d processes: %.0f ghosts and %.0f bytes per step (%zu bytes a ghost), %llu migrations, "
          "imbalance %.2f at the start, %.2f at worst, %.2f at the end (%zu re-cuts)\n",
          comm.size(), report["ghosts_per_step"].get<double>(), report["bytes_per_step"].get<double>(),
          sizeof(crowd::Ghost), static_cast<unsigned long long>(report["migrations"].get<std::uint64_t>()), b.initial,
          b.worst, b.last, b.recuts.size());
    }
  } catch (const std::exception& e) {
    // One process's failure must end them all, not leave the others waiting.
    std::fprintf(stderr, "simhuman crowd: process %d of %d: %s (%s)\n", comm.rank(), comm.size(), e.what(),
                 ck ? ck->describe().c_str() : "no checkpoint written");
    std::fflush(stderr);
    if (comm.size() > 1) comm.abort(2);
    throw;
  }
}
#endif

void setup(CLI::App& root) {
  auto o = std::make_shared<CrowdOptions>();
  CLI::App* cmd = root.add_subcommand(
      "crowd", "Run a crowd scene: full humans navigate the floor plan, avoid each other and leave by the exits");
  cmd->add_option("scene", o->scene, "Crowd scene file (.json with a \"plan\"; see docs/crowds.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--seconds", o->seconds, "Simulated seconds at most (the run stops when everyone is out)")
      ->check(simhuman::app::FiniteRange(0.0, 36000.0))
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads including the main one (0: all cores)")
      ->check(CLI::Range(0u, 256u));
  cmd->add_option("--seed", o->seed, "Seed for the people (default: the scene's crowd.seed)")
      ->check(CLI::Range(0LL, 9'000'000'000'000'000'000LL));
  cmd->add_flag("--json", o->json, "Print the report as JSON");
  cmd->add_flag("--verify", o->verify, "Replay on one thread and compare world hashes");
  cmd->add_option("--plots", o->plots,
                  "Write PNG plots into this folder (people inside, fundamental diagram, density map)");
  cmd->add_flag("--points", o->points, "Move people as points (no walk machine): the behaviour level of detail");
  cmd->add_option("--video", o->video, "Film the run into this MP4 (headless, EGL, through ffmpeg)");
  cmd->add_option("--fps", o->fps, "Video frames per simulated second")
      ->check(simhuman::app::FiniteRange(1.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--width", o->width, "Video width in pixels (even)")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  cmd->add_option("--height", o->height, "Video height in pixels (even)")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  cmd->add_option("--follow", o->follow,
                  "The person the video's Trace camera follows (from 0, as docs/crowds.md §1 numbers them; default: "
                  "the scene's crowd.camera_follow, else an overview of the plan)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--mpi-timeout", o->mpi_timeout,
                  "Under mpirun: seconds a process waits for the others before it stops the run naming them")
      ->check(simhuman::app::FiniteRange(1.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--rebalance", o->rebalance_s,
                  "Under mpirun: simulated seconds between checks of the people per process (0: never re-cut)")
      ->check(simhuman::app::FiniteRange(0.0, 36000.0))
      ->capture_default_str();
  cmd->add_option("--checkpoint", o->checkpoint,
                  "Save the run to this file at its end (and every --checkpoint-every S); --resume goes on from it");
  cmd->add_option("--checkpoint-every", o->checkpoint_every,
                  "Simulated seconds between checkpoints (whole seconds; 0: only at the end)")
      ->check(simhuman::app::FiniteRange(0.0, 36000.0));
  cmd->add_option("--resume", o->resume,
                  "Go on from this checkpoint (of the same scene and seed; any number of processes) to --seconds")
      ->check(CLI::ExistingFile);
  cmd->add_option("--video-seconds", o->video_seconds,
                  "Simulated seconds to film from the start (default: the whole run; the run goes on after it)")
      ->check(simhuman::app::FiniteRange(0.0, 36000.0));
  cmd->callback([o, cmd] {
    if (!o->video.empty() && (o->width % 2 || o->height % 2))
      throw CLI::ValidationError("--width/--height", "a video needs even sizes, got " + std::to_string(o->width) + "x" +
                                                         std::to_string(o->height));
    if (o->video.empty())
      for (const char* flag : {"--fps", "--width", "--height", "--follow", "--video-seconds"})
        if (cmd->count(flag) > 0) throw CLI::ValidationError(flag, "only with --video FILE");
    if (!o->video.empty() && (!o->checkpoint.empty() || !o->resume.empty()))
      throw CLI::ValidationError("--video", "not with --checkpoint or --resume (film a run from its start)");
    if (cmd->count("--checkpoint-every") > 0 && o->checkpoint.empty())
      throw CLI::ValidationError("--checkpoint-every", "only with --checkpoint FILE");
    const io::Scene scene = io::read_scene(o->scene);
#ifdef SIMHUMAN_WITH_MPI
    if (crowd::MpiComm::launched()) {
      if (o->verify) throw CLI::ValidationError("--verify", "not under mpirun (run one process for it)");
      run_distributed(scene, *o);
      return;
    }
#endif
    Outcome main = run(scene, *o, o->threads, true);
    if (o->verify) {
      const Outcome replay = run(scene, *o, 1, false);
      main.report["replay_hash"] = hex(replay.hash);
      main.report["deterministic"] = replay.hash == main.hash;
    }
    if (o->json)
      std::cout << main.report.dump(2) << '\n';
    else
      print_text(main.report);
    if (o->verify && !main.report["deterministic"].get<bool>()) throw CLI::RuntimeError(1);
  });
}

const simhuman::app::RegisterCommand registered{"crowd", setup};

}  // namespace
