// The scheduler: named systems in stages, grouped in named sets, ordered by
// explicit before/after constraints (between systems, between sets, or a system
// and a set) and by their declared access, run on a thread pool.
//
// Stages run in this order every frame: Input once, FixedUpdate zero or more times
// (a fixed-step accumulator: the simulation rate does not depend on the frame rate,
// and catch-up is capped), Update once, Render once.
//
// Sets are how modules compose without knowing each other's systems: a plugin puts
// its systems in a set (`.in_set("locomotion")`), sets are ordered against each
// other (`configure_set("posing").after("locomotion")`), and a newcomer orders its
// own system against a set (`.after("locomotion").before("posing")`). A set may be
// in another set; a constraint on a set applies to every system in it (in the same
// stage). Run conditions (`run_if`) and set_enabled switch systems or whole sets
// off; a skipped system's successors still run.
//
// Within a stage, two systems whose access conflicts (one writes what the other
// reads or writes, or one is exclusive) never run at the same time. If the user
// gave no order between them, build() reports the pair as an ambiguity and orders
// them by registration (or throws, with Options::strict; `ambiguous_with` accepts a
// pair on purpose). So for any thread count every system sees the same data, and
// each system's CommandBuffer is applied at the end of the stage in the same
// order: 1 and N threads end in the same state.
//
// When a system throws, the systems ordered after it in its stage are skipped, the
// others still run, the stage's commands are all discarded and the first failure in
// the stage's order is rethrown as a SystemError naming the system: again the same
// state for 1 and N threads.
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <iosfwd>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "ecs/resources.hpp"
#include "ecs/system.hpp"

namespace simhuman::ecs {

/// A system threw: names the system and its stage; cause() is the original exception.
class SystemError : public Error {
 public:
  SystemError(std::string system, std::string stage, const std::string& message, std::exception_ptr cause)
      : Error("system '" + system + "' (" + stage + "): " + message),
        system_(std::move(system)),
        stage_(std::move(stage)),
        cause_(std::move(cause)) {}
  const std::string& system() const { return system_; }
  const std::string& stage() const { return stage_; }
  const std::exception_ptr& cause() const { return cause_; }

 private:
  std::string system_, stage_;
  std::exception_ptr cause_;
};

/// A run condition: a function of read-only parameters (Query of const terms,
/// Res<const T>, OptRes<const T>, const World&) that returns bool.
struct Condition {
  std::string label;
  Access access;
  std::function<bool(SystemContext&)> test;
};

/// Builds a Condition from such a function; throws ecs::Error when it writes.
template <typename F>
Condition make_condition(F fn, std::string label = "condition") {
  using Args = typename detail::Signature<F>::Args;
  Condition c;
  c.label = std::move(label);
  detail::declare_params<F>(c.access, static_cast<Args*>(nullptr));
  if (!c.access.read_only()) throw Error("run condition '" + c.label + "' must only read (const terms, Res<const T>)");
  c.test = [fn = std::move(fn)](SystemContext& ctx) mutable {
    return static_cast<bool>(detail::invoke_params(fn, ctx, static_cast<Args*>(nullptr)));
  };
  return c;
}

/// Conditions for run_if.
namespace conditions {
/// True while some entity has a T (e.g. skip the ball physics when there is no ball).
template <typename T>
Condition any_with() {
  return make_condition([](Query<const T> q) { return q.count() > 0; },
                        "any_with<" + std::string(type_name<T>()) + ">");
}
/// True while the world has a resource T.
template <typename T>
Condition resource_exists() {
  return make_condition([](OptRes<const T> r) { return static_cast<bool>(r); },
                        "resource_exists<" + std::string(type_name<T>()) + ">");
}
}  // namespace conditions

enum class Stage : unsigned char { Input, FixedUpdate, Update, Render };
inline constexpr int kStageCount = 4;
const char* stage_name(Stage s);

/// Timing of one system, kept by the scheduler.
struct SystemStats {
  std::uint64_t calls = 0;
  std::uint64_t skipped = 0;  ///< runs skipped by a run condition, set_enabled, or a failed predecessor
  std::uint64_t total_ns = 0;
  std::uint64_t last_ns = 0;
  std::uint64_t max_ns = 0;
  double mean_us() const { return calls ? static_cast<double>(total_ns) / static_cast<double>(calls) / 1000.0 : 0.0; }
};

/// Two systems that conflict with no order between them.
struct Ambiguity {
  std::string first, second;                         ///< in registration order (the order they were given)
  std::vector<std::string> on;                       ///< the conflicting types
  std::vector<std::string> first_sets, second_sets;  ///< the sets each is in (innermost first)
};

/// What one call of Scheduler::frame did.
struct FrameReport {
  int fixed_steps = 0;    ///< FixedUpdate runs this frame
  int dropped_steps = 0;  ///< whole fixed steps discarded by the catch-up cap
  double alpha = 0;       ///< leftover fraction of a fixed step
};

class Scheduler;

/// Returned by Scheduler::add (or Scheduler::system) to refine a system's registration.
class SystemBuilder {
 public:
  /// Runs after / before a system or every system of a set (same stage).
  SystemBuilder& after(std::string name);
  SystemBuilder& before(std::string name);
  /// Puts the system in a set (created on first mention); a system may be in several.
  SystemBuilder& in_set(std::string set);
  /// Runs only when the condition holds (see make_condition; several must all hold).
  template <typename F>
  SystemBuilder& run_if(F fn) {
    return run_if_condition(make_condition(std::move(fn)));
  }
  SystemBuilder& run_if(Condition c) { return run_if_condition(std::move(c)); }
  /// Accepts a conflict with a system or every system of a set without an order
  /// between them (not reported, not an error in strict mode).
  SystemBuilder& ambiguous_with(std::string name);
  template <typename... Ts>
  SystemBuilder& reads() {
    (access().component<Ts>(false), ...);
    return *this;
  }
  template <typename... Ts>
  SystemBuilder& writes() {
    (access().component<Ts>(true), ...);
    return *this;
  }
  template <typename... Ts>
  SystemBuilder& reads_resource() {
    (access().resource<Ts>(false), ...);
    return *this;
  }
  template <typename... Ts>
  SystemBuilder& writes_resource() {
    (access().resource<Ts>(true), ...);
    return *this;
  }
  SystemBuilder& exclusive();
  /// Runs the system on the thread that calls frame() / run_stage (one that owns a
  /// GL context or a window), never on a pool worker. Other systems may still run
  /// on the workers at the same time.
  SystemBuilder& on_main_thread();
  /// Makes the system a sync point: its commands are applied as soon as it returns,
  /// so the systems after it in the stage see its spawns, adds and removes in the
  /// same step. Nothing else in the stage runs at the same time as it (it is ordered
  /// against every other system of its stage, by registration where nothing else
  /// orders them, without reporting those pairs). Commands applied this way stay
  /// applied if a later system of the stage fails.
  SystemBuilder& sync_point();

 private:
  friend class Scheduler;
  SystemBuilder(Scheduler& s, std::size_t i) : s_(s), i_(i) {}
  SystemBuilder& run_if_condition(Condition c);
  Access& access();
  Scheduler& s_;
  std::size_t i_;
};

/// Returned by Scheduler::configure_set to order and condition a set.
class SetBuilder {
 public:
  /// Every system of this set runs after / before that system or every system of that set.
  SetBuilder& after(std::string name);
  SetBuilder& before(std::string name);
  /// Nests this set in another: the outer set's order and conditions apply to it.
  SetBuilder& in_set(std::string set);
  template <typename F>
  SetBuilder& run_if(F fn) {
    return run_if_condition(make_condition(std::move(fn)));
  }
  SetBuilder& run_if(Condition c) { return run_if_condition(std::move(c)); }
  SetBuilder& ambiguous_with(std::string name);

 private:
  friend class Scheduler;
  SetBuilder(Scheduler& s, std::size_t i) : s_(s), i_(i) {}
  SetBuilder& run_if_condition(Condition c);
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

  /// Declares (or refines) a set. Idempotent: constraints add up.
  SetBuilder configure_set(const std::string& name);
  /// Refines an already registered system (a plugin's, say); throws if unknown.
  SystemBuilder system(const std::string& name);
  /// Removes a system; false if there was none of that name. Constraints other
  /// systems have on it by name become errors at build (constraints on sets do not).
  bool remove(const std::string& name);
  /// Switches a system or a whole set on or off (takes effect at the next run).
  void set_enabled(const std::string& name, bool on);
  bool enabled(const std::string& name) const;
  bool has_system(const std::string& name) const;
  bool has_set(const std::string& name) const;
  /// Every system's name, in registration order.
  std::vector<std::string> systems() const;
  /// The sets a system is in, directly or through nesting.
  std::vector<std::string> sets_of(const std::string& system) const;

  /// Registers an event type: adds the Events<E> resource to the world (if missing)
  /// and updates it at the start of every frame (events live two frames).
  template <typename E>
  Events<E>& add_event(World& w) {
    if (std::find(event_types_.begin(), event_types_.end(), type_id<Events<E>>()) == event_types_.end()) {
      event_types_.push_back(type_id<Events<E>>());
      event_updaters_.push_back([](World& world) {
        if (Events<E>* q = world.try_resource<Events<E>>()) q->update();
      });
    }
    if (Events<E>* q = w.try_resource<Events<E>>()) return *q;
    return w.emplace_resource<Events<E>>();
  }
  /// Updates every registered event queue (frame() does this first).
  void update_events(World& w);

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
  /// Makes ambiguities throw at build (Options::strict, switched later).
  void set_strict(bool strict);

 private:
  friend class SystemBuilder;
  friend class SetBuilder;
  struct System {
    std::string name;
    Stage stage{};
    Access access;     // declared by the parameters and the builder
    Access effective;  // plus the access of every condition that applies (build)
    std::vector<std::string> after, before, sets, ambiguous;
    std::vector<Condition> conditions;
    std::vector<std::size_t> all_sets;  // indices into sets_, transitive (build)
    bool enabled = true;
    bool main_thread = false;
    bool sync = false;
    std::function<void(SystemContext&)> run;
    SystemStats stats;
    CommandBuffer commands;
    Locals locals;
  };
  struct Set {
    std::string name;
    std::vector<std::string> after, before, parents, ambiguous;
    std::vector<Condition> conditions;
    bool enabled = true;
  };
  struct StageGraph {
    std::vector<std::size_t> order;                    // system indices, topological
    std::vector<std::vector<std::size_t>> successors;  // by position in order
    std::vector<std::size_t> indegree;                 // by position in order
  };

  SystemBuilder add_system(std::unique_ptr<System> s);
  std::size_t set_index(const std::string& name);          // creates the set if new
  std::size_t find_system(const std::string& name) const;  // SIZE_MAX if none
  std::size_t find_set(const std::string& name) const;
  bool should_run(World& w, System& s);
  void run_one(World& w, System& s);
  void ensure_built();

  // build()'s phases, in order (scheduler.cpp).
  using Matrix = std::vector<std::vector<char>>;                     // [row][column]: 0 or 1
  using IndexPairs = std::set<std::pair<std::size_t, std::size_t>>;  // unordered pairs of system indices, (min, max)
  /// Each system's sets (transitively) and effective access; in_set[set][system].
  Matrix resolve_membership();
  /// The order graph's edges (a node per system, then a begin and an end per set).
  std::vector<std::vector<std::size_t>> order_graph() const;
  /// reach[u][v]: a path u -> v in the order graph; throws on cycles and on orders against the stages.
  Matrix reachability() const;
  IndexPairs accepted_ambiguities(const Matrix& in_set) const;
  /// One stage's graph; unaccepted ambiguities go to ambiguities_.
  StageGraph stage_graph(int stage, const Matrix& reach, const IndexPairs& accepted);
  [[noreturn]] void throw_ambiguities() const;

  // run_stage()'s executors (scheduler.cpp).
  struct StageFailure;  // the first failure in a stage's order
  /// Runs the system at position k of the stage's order, or skips it if poisoned; false
  /// if it was skipped or failed (its successors are poisoned then).
  bool run_unless_poisoned(World& w, std::size_t k, System& sys, bool poisoned, StageFailure& failure);
  void run_serial(World& w, const StageGraph& g, StageFailure& failure);
  void run_parallel(World& w, const StageGraph& g, StageFailure& failure);

  Options options_;
  std::unique_ptr<ThreadPool> pool_;
  std::vector<std::unique_ptr<System>> systems_;
  std::vector<std::unique_ptr<Set>> sets_;
  std::vector<TypeId> event_types_;
  std::vector<std::function<void(World&)>> event_updaters_;
  StageGraph graphs_[kStageCount];
  std::vector<Ambiguity> ambiguities_;
  bool built_ = false;
  std::int64_t accumulator_flicks_ = 0;  // flicks, see frame()
};

}  // namespace simhuman::ecs
