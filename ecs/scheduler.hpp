// The scheduler: named systems in stages, ordered by explicit before/after
// constraints and by their declared access, run on a thread pool.
//
// Stages run in this order every frame: Input once, FixedUpdate zero or more times
// (a fixed-step accumulator: the simulation rate does not depend on the frame rate,
// and catch-up is capped), Update once, Render once.
//
// Within a stage, two systems whose access conflicts (one writes what the other
// reads or writes, or one is exclusive) never run at the same time. If the user
// gave no order between them, build() reports the pair as an ambiguity and orders
// them by registration (or throws, with Options::strict). So for any thread count
// every system sees the same data, and each system's CommandBuffer is applied at
// the end of the stage in the same order: 1 and N threads end in the same state.
#pragma once
#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "ecs/resources.hpp"
#include "ecs/system.hpp"

namespace simhuman::ecs {

enum class Stage : unsigned char { Input, FixedUpdate, Update, Render };
inline constexpr int kStageCount = 4;
const char* stage_name(Stage s);

/// Timing of one system, kept by the scheduler.
struct SystemStats {
  std::uint64_t calls = 0;
  std::uint64_t total_ns = 0;
  std::uint64_t last_ns = 0;
  std::uint64_t max_ns = 0;
  double mean_us() const { return calls ? static_cast<double>(total_ns) / calls / 1000.0 : 0.0; }
};

/// Two systems that conflict with no order between them.
struct Ambiguity {
  std::string first, second;        ///< in registration order (the order they were given)
  std::vector<std::string> on;      ///< the conflicting types
};

/// What one call of Scheduler::frame did.
struct FrameReport {
  int fixed_steps = 0;       ///< FixedUpdate runs this frame
  int dropped_steps = 0;     ///< whole fixed steps discarded by the catch-up cap
  double alpha = 0;          ///< leftover fraction of a fixed step
};

class Scheduler;

/// Returned by Scheduler::add to refine a system's registration.
class SystemBuilder {
 public:
  SystemBuilder& after(std::string name);
  SystemBuilder& before(std::string name);
  template <typename... Ts>
  SystemBuilder& reads() { (access().component<Ts>(false), ...); return *this; }
  template <typename... Ts>
  SystemBuilder& writes() { (access().component<Ts>(true), ...); return *this; }
  template <typename... Ts>
  SystemBuilder& reads_resource() { (access().resource<Ts>(false), ...); return *this; }
  template <typename... Ts>
  SystemBuilder& writes_resource() { (access().resource<Ts>(true), ...); return *this; }
  SystemBuilder& exclusive();

 private:
  friend class Scheduler;
  SystemBuilder(Scheduler& s, std::size_t i) : s_(s), i_(i) {}
  Access& access();
  Scheduler& s_;
  std::size_t i_;
};

class Scheduler {
 public:
  struct Options {
    unsigned threads = 0;        ///< pool participants; 0 = hardware threads
    double fixed_dt = 1.0 / 60;  ///< seconds per FixedUpdate step
    int max_fixed_steps = 8;     ///< catch-up cap per frame
    bool strict = false;         ///< ambiguities throw instead of being ordered by registration
  };
  Scheduler() : Scheduler(Options{}) {}
  explicit Scheduler(Options o);
  ~Scheduler();

  /// Registers a system. fn's parameters declare its access (see system.hpp).
  template <typename F>
  SystemBuilder add(std::string name, Stage stage, F fn) {
    using Args = typename detail::Signature<F>::Args;
    auto s = std::make_unique<System>();
    s->name = std::move(name);
    s->stage = stage;
    detail::declare_params<F>(s->access, static_cast<Args*>(nullptr));
    s->run = [fn = std::move(fn)](SystemContext& c) mutable {
      detail::invoke_params(fn, c, static_cast<Args*>(nullptr));
    };
    return add_system(std::move(s));
  }

  /// Orders every stage; throws ecs::Error on unknown names, cycles, duplicate
  /// names, or (strict) ambiguities. Called by the first run if not called before.
  void build();
  const std::vector<Ambiguity>& ambiguities() const { return ambiguities_; }
  /// The order systems of a stage run in with one thread (a valid topological order).
  std::vector<std::string> order(Stage s) const;

  /// Runs one stage once (Time::dt as set by the caller).
  void run_stage(World& w, Stage s);
  /// Runs a frame that covers `real_dt` seconds: Input, FixedUpdate as the
  /// accumulator allows, Update, Render. Creates the Time resource if missing.
  FrameReport frame(World& w, double real_dt);

  const SystemStats& stats(const std::string& name) const;
  /// A table of per-system timings, one line per system, by stage.
  void print_timings(std::ostream& os) const;
  void reset_timings();
  ThreadPool& pool() { return *pool_; }
  const Options& options() const { return options_; }

 private:
  friend class SystemBuilder;
  struct System {
    std::string name;
    Stage stage{};
    Access access;
    std::vector<std::string> after, before;
    std::function<void(SystemContext&)> run;
    SystemStats stats;
    CommandBuffer commands;
  };
  struct StageGraph {
    std::vector<std::size_t> order;                   // system indices, topological
    std::vector<std::vector<std::size_t>> successors; // by position in order
    std::vector<std::size_t> indegree;                // by position in order
  };

  SystemBuilder add_system(std::unique_ptr<System> s);
  void run_one(World& w, System& s);
  void ensure_built();

  Options options_;
  std::unique_ptr<ThreadPool> pool_;
  std::vector<std::unique_ptr<System>> systems_;
  StageGraph graphs_[kStageCount];
  std::vector<Ambiguity> ambiguities_;
  bool built_ = false;
  std::int64_t accumulator_flicks_ = 0;  // flicks, see frame()
};

}  // namespace simhuman::ecs
