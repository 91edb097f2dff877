// Scheduler: stage graphs (explicit constraints plus conflict edges), the
// parallel executor, the fixed-step accumulator and per-system timing.
#include "ecs/scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <iomanip>
#include <map>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>

namespace simhuman::ecs {

// ---- Access ------------------------------------------------------------------

void Access::add(AccessItem::Kind k, TypeId id, bool write, std::string_view name) {
  for (AccessItem& it : items)
    if (it.kind == k && it.id == id) {
      it.write = it.write || write;
      return;
    }
  items.push_back(AccessItem{k, id, write, std::string(name)});
}

bool Access::allows(AccessItem::Kind k, TypeId id, bool write) const {
  if (exclusive) return true;
  for (const AccessItem& it : items)
    if (it.kind == k && it.id == id) return it.write || !write;
  return reads_world && !write;
}

std::vector<std::string> Access::conflicts(const Access& a, const Access& b) {
  std::vector<std::string> on;
  if (a.exclusive || b.exclusive) {
    on.emplace_back("World& (exclusive)");
    return on;
  }
  for (const AccessItem& x : a.items)
    for (const AccessItem& y : b.items)
      if (x.kind == y.kind && x.id == y.id && (x.write || y.write)) on.push_back(x.name);
  // Reading the whole world conflicts with every write of the other.
  for (const auto& [reader, other] : {std::pair{&a, &b}, std::pair{&b, &a}})
    if (reader->reads_world)
      for (const AccessItem& y : other->items)
        if (y.write && std::find(on.begin(), on.end(), y.name) == on.end()) on.push_back(y.name + " (vs const World&)");
  return on;
}

void Access::merge(const Access& o) {
  for (const AccessItem& it : o.items) add(it.kind, it.id, it.write, it.name);
  exclusive = exclusive || o.exclusive;
  reads_world = reads_world || o.reads_world;
}

bool Access::read_only() const {
  if (exclusive) return false;
  for (const AccessItem& it : items)
    if (it.write) return false;
  return true;
}

void SystemContext::require(AccessItem::Kind k, TypeId id, bool write, std::string_view type) const {
  if (!access_.allows(k, id, write))
    throw Error("system '" + std::string(name_) + "' " + (write ? "writes" : "reads") + " " +
                (k == AccessItem::Kind::Resource ? "resource " : "component ") + std::string(type) +
                " without declaring it");
}

// ---- SystemBuilder / SetBuilder -------------------------------------------------

Access& SystemBuilder::access() {
  s_.built_ = false;
  return s_.systems_[i_]->access;
}
SystemBuilder& SystemBuilder::after(std::string name) {
  s_.systems_[i_]->after.push_back(std::move(name));
  s_.built_ = false;
  return *this;
}
SystemBuilder& SystemBuilder::before(std::string name) {
  s_.systems_[i_]->before.push_back(std::move(name));
  s_.built_ = false;
  return *this;
}
SystemBuilder& SystemBuilder::in_set(std::string set) {
  s_.set_index(set);
  auto& sets = s_.systems_[i_]->sets;
  if (std::find(sets.begin(), sets.end(), set) == sets.end()) sets.push_back(std::move(set));
  s_.built_ = false;
  return *this;
}
SystemBuilder& SystemBuilder::run_if_condition(Condition c) {
  s_.systems_[i_]->conditions.push_back(std::move(c));
  s_.built_ = false;
  return *this;
}
SystemBuilder& SystemBuilder::ambiguous_with(std::string name) {
  s_.systems_[i_]->ambiguous.push_back(std::move(name));
  s_.built_ = false;
  return *this;
}
SystemBuilder& SystemBuilder::exclusive() {
  access().exclusive = true;
  return *this;
}
SystemBuilder& SystemBuilder::sync_point() {
  s_.systems_[i_]->sync = true;
  s_.built_ = false;
  return *this;
}
SystemBuilder& SystemBuilder::on_main_thread() {
  s_.systems_[i_]->main_thread = true;
  return *this;
}

SetBuilder& SetBuilder::after(std::string name) {
  s_.sets_[i_]->after.push_back(std::move(name));
  s_.built_ = false;
  return *this;
}
SetBuilder& SetBuilder::before(std::string name) {
  s_.sets_[i_]->before.push_back(std::move(name));
  s_.built_ = false;
  return *this;
}
SetBuilder& SetBuilder::in_set(std::string set) {
  s_.set_index(set);
  auto& parents = s_.sets_[i_]->parents;
  if (std::find(parents.begin(), parents.end(), set) == parents.end()) parents.push_back(std::move(set));
  s_.built_ = false;
  return *this;
}
SetBuilder& SetBuilder::run_if_condition(Condition c) {
  s_.sets_[i_]->conditions.push_back(std::move(c));
  s_.built_ = false;
  return *this;
}
SetBuilder& SetBuilder::ambiguous_with(std::string name) {
  s_.sets_[i_]->ambiguous.push_back(std::move(name));
  s_.built_ = false;
  return *this;
}

// ---- Scheduler -----------------------------------------------------------------

const char* stage_name(Stage s) {
  switch (s) {
    case Stage::Input:
      return "input";
    case Stage::FixedUpdate:
      return "fixed";
    case Stage::Update:
      return "update";
    case Stage::Render:
      return "render";
  }
  return "?";
}

Scheduler::Scheduler(Options o) : options_(o) {
  if (!(options_.fixed_dt > 0) || !std::isfinite(options_.fixed_dt))
    throw Error("Scheduler: fixed_dt must be a positive number of seconds");
  if (options_.max_fixed_steps < 1) throw Error("Scheduler: max_fixed_steps must be at least 1");
  pool_ = std::make_unique<ThreadPool>(options_.threads);
}

Scheduler::~Scheduler() = default;

SystemBuilder Scheduler::add_system(std::unique_ptr<System> s) {
  if (s->name.empty()) throw Error("a system needs a name");
  if (find_system(s->name) != SIZE_MAX) throw Error("two systems are named '" + s->name + "'");
  if (find_set(s->name) != SIZE_MAX) throw Error("'" + s->name + "' is already the name of a set");
  systems_.push_back(std::move(s));
  built_ = false;
  return SystemBuilder(*this, systems_.size() - 1);
}

std::size_t Scheduler::find_system(const std::string& name) const {
  for (std::size_t i = 0; i < systems_.size(); ++i)
    if (systems_[i]->name == name) return i;
  return SIZE_MAX;
}
std::size_t Scheduler::find_set(const std::string& name) const {
  for (std::size_t i = 0; i < sets_.size(); ++i)
    if (sets_[i]->name == name) return i;
  return SIZE_MAX;
}
std::size_t Scheduler::set_index(const std::string& name) {
  if (name.empty()) throw Error("a set needs a name");
  if (std::size_t i = find_set(name); i != SIZE_MAX) return i;
  if (find_system(name) != SIZE_MAX) throw Error("'" + name + "' is already the name of a system, not a set");
  sets_.push_back(std::make_unique<Set>());
  sets_.back()->name = name;
  built_ = false;
  return sets_.size() - 1;
}

SetBuilder Scheduler::configure_set(const std::string& name) { return SetBuilder(*this, set_index(name)); }

SystemBuilder Scheduler::system(const std::string& name) {
  const std::size_t i = find_system(name);
  if (i == SIZE_MAX) throw Error("no system named '" + name + "'");
  return SystemBuilder(*this, i);
}

bool Scheduler::remove(const std::string& name) {
  const std::size_t i = find_system(name);
  if (i == SIZE_MAX) return false;
  systems_.erase(systems_.begin() + static_cast<std::ptrdiff_t>(i));
  for (auto& g : graphs_) g = {};
  built_ = false;
  return true;
}

void Scheduler::set_enabled(const std::string& name, bool on) {
  if (std::size_t i = find_system(name); i != SIZE_MAX) {
    systems_[i]->enabled = on;
    return;
  }
  if (std::size_t i = find_set(name); i != SIZE_MAX) {
    sets_[i]->enabled = on;
    return;
  }
  throw Error("set_enabled: no system or set named '" + name + "'");
}

bool Scheduler::enabled(const std::string& name) const {
  if (std::size_t i = find_system(name); i != SIZE_MAX) return systems_[i]->enabled;
  if (std::size_t i = find_set(name); i != SIZE_MAX) return sets_[i]->enabled;
  throw Error("enabled: no system or set named '" + name + "'");
}

bool Scheduler::has_system(const std::string& name) const { return find_system(name) != SIZE_MAX; }
bool Scheduler::has_set(const std::string& name) const { return find_set(name) != SIZE_MAX; }

std::vector<std::string> Scheduler::systems() const {
  std::vector<std::string> names;
  for (const auto& s : systems_) names.push_back(s->name);
  return names;
}

std::vector<std::string> Scheduler::sets_of(const std::string& system) const {
  const std::size_t i = find_system(system);
  if (i == SIZE_MAX) throw Error("no system named '" + system + "'");
  // Breadth first from the system's own sets, so the innermost come first.
  std::vector<std::string> out;
  std::vector<std::string> todo = systems_[i]->sets;
  for (std::size_t k = 0; k < todo.size(); ++k) {
    if (std::find(out.begin(), out.end(), todo[k]) != out.end()) continue;
    out.push_back(todo[k]);
    if (std::size_t j = find_set(todo[k]); j != SIZE_MAX)
      for (const auto& p : sets_[j]->parents) todo.push_back(p);
  }
  return out;
}

void Scheduler::update_events(World& w) {
  for (auto& u : event_updaters_) u(w);
}

void Scheduler::set_strict(bool strict) {
  options_.strict = strict;
  built_ = false;
}

void Scheduler::ensure_built() {
  if (!built_) build();
}

Scheduler::Matrix Scheduler::resolve_membership() {
  const std::size_t total = systems_.size();
  // Transitive set membership of each system, and each system's effective access
  // (its own plus that of every run condition that applies to it).
  Matrix in_set(sets_.size(), std::vector<char>(total, 0));
  for (std::size_t i = 0; i < total; ++i) {
    System& sys = *systems_[i];
    sys.all_sets.clear();
    for (const std::string& name : sets_of(sys.name)) {
      const std::size_t j = find_set(name);
      if (j == SIZE_MAX) throw Error("system '" + sys.name + "' is in unknown set '" + name + "'");
      sys.all_sets.push_back(j);
      in_set[j][i] = 1;
    }
    sys.effective = sys.access;
    for (const Condition& c : sys.conditions) sys.effective.merge(c.access);
    for (std::size_t j : sys.all_sets)
      for (const Condition& c : sets_[j]->conditions) sys.effective.merge(c.access);
  }
  for (std::size_t j = 0; j < sets_.size(); ++j) {
    // A set nested in itself (through parents) would order its systems against themselves.
    std::vector<std::string> todo = sets_[j]->parents;
    for (std::size_t k = 0; k < todo.size() && k < 4 * sets_.size() + 4; ++k) {
      if (todo[k] == sets_[j]->name) throw Error("set '" + sets_[j]->name + "' is nested in itself");
      if (std::size_t p = find_set(todo[k]); p != SIZE_MAX)
        for (const auto& q : sets_[p]->parents) todo.push_back(q);
    }
  }
  return in_set;
}

std::vector<std::vector<std::size_t>> Scheduler::order_graph() const {
  // The order graph: a node per system, and two per set (its begin and its end),
  // so order passes through sets even when they are empty (a plugin was left out):
  //   member m of S:        S.begin -> m -> S.end
  //   S nested in T:        T.begin -> S.begin, S.end -> T.end
  //   X before Y:           end(X) -> begin(Y), where a system is its own begin and end
  const std::size_t total = systems_.size();
  const std::size_t nodes = total + 2 * sets_.size();
  auto begin_of = [&](std::size_t set) { return total + 2 * set; };
  auto end_of = [&](std::size_t set) { return total + 2 * set + 1; };
  std::vector<std::vector<std::size_t>> out(nodes);
  auto resolve = [&](const std::string& name, const std::string& who, bool as_end) {
    if (std::size_t i = find_system(name); i != SIZE_MAX) return i;
    if (std::size_t j = find_set(name); j != SIZE_MAX) return as_end ? end_of(j) : begin_of(j);
    throw Error(who + " is ordered against unknown system or set '" + name + "'");
  };
  for (std::size_t i = 0; i < total; ++i) {
    const System& sys = *systems_[i];
    const std::string who = "system '" + sys.name + "'";
    for (const std::string& set : sys.sets) {
      const std::size_t j = find_set(set);
      out[begin_of(j)].push_back(i);
      out[i].push_back(end_of(j));
    }
    for (const auto& a : sys.after) out[resolve(a, who, true)].push_back(i);
    for (const auto& b : sys.before) out[i].push_back(resolve(b, who, false));
  }
  for (std::size_t j = 0; j < sets_.size(); ++j) {
    const Set& set = *sets_[j];
    const std::string who = "set '" + set.name + "'";
    out[begin_of(j)].push_back(end_of(j));
    for (const std::string& parent : set.parents) {
      const std::size_t p = find_set(parent);
      out[begin_of(p)].push_back(begin_of(j));
      out[end_of(j)].push_back(end_of(p));
    }
    for (const auto& a : set.after) out[resolve(a, who, true)].push_back(begin_of(j));
    for (const auto& b : set.before) out[end_of(j)].push_back(resolve(b, who, false));
  }
  return out;
}

Scheduler::Matrix Scheduler::reachability() const {
  const std::vector<std::vector<std::size_t>> out = order_graph();
  const std::size_t total = systems_.size();
  const std::size_t nodes = out.size();
  auto node_name = [&](std::size_t v) {
    if (v < total) return "'" + systems_[v]->name + "'";
    return "set '" + sets_[(v - total) / 2]->name + "'";
  };
  // reach[u][v]: a path u -> v of at least one edge.
  Matrix reach(nodes, std::vector<char>(nodes, 0));
  for (std::size_t u = 0; u < nodes; ++u) {
    std::vector<std::size_t> stack(out[u].begin(), out[u].end());
    while (!stack.empty()) {
      const std::size_t v = stack.back();
      stack.pop_back();
      if (reach[u][v]) continue;
      reach[u][v] = 1;
      for (std::size_t w : out[v]) stack.push_back(w);
    }
  }
  for (std::size_t u = 0; u < nodes; ++u)
    if (reach[u][u]) {
      std::string cycle;
      for (std::size_t v = 0; v < nodes; ++v)
        if (reach[u][v] && reach[v][u]) cycle += (cycle.empty() ? "" : ", ") + node_name(v);
      throw Error("ordering cycle among: " + cycle);
    }
  for (std::size_t x = 0; x < total; ++x)
    for (std::size_t y = 0; y < total; ++y)
      if (reach[x][y] && static_cast<int>(systems_[x]->stage) > static_cast<int>(systems_[y]->stage))
        throw Error("'" + systems_[x]->name + "' (" + stage_name(systems_[x]->stage) + ") is ordered before '" +
                    systems_[y]->name + "' (" + stage_name(systems_[y]->stage) + "), but its stage runs later");
  return reach;
}

Scheduler::IndexPairs Scheduler::accepted_ambiguities(const Matrix& in_set) const {
  const std::size_t total = systems_.size();
  // Accepted ambiguities, as unordered pairs of system indices.
  auto targets = [&](const std::string& name, const std::string& who) {
    std::vector<std::size_t> t;
    if (std::size_t i = find_system(name); i != SIZE_MAX) {
      t.push_back(i);
    } else if (std::size_t j = find_set(name); j != SIZE_MAX) {
      for (std::size_t i = 0; i < total; ++i)
        if (in_set[j][i]) t.push_back(i);
    } else {
      throw Error(who + " accepts ambiguity with unknown system or set '" + name + "'");
    }
    return t;
  };
  IndexPairs accepted;
  auto accept = [&](const std::vector<std::size_t>& xs, const std::string& name, const std::string& who) {
    for (std::size_t x : xs)
      for (std::size_t y : targets(name, who)) accepted.insert({std::min(x, y), std::max(x, y)});
  };
  for (std::size_t i = 0; i < total; ++i)
    for (const auto& n : systems_[i]->ambiguous) accept({i}, n, "system '" + systems_[i]->name + "'");
  for (std::size_t j = 0; j < sets_.size(); ++j)
    for (const auto& n : sets_[j]->ambiguous) accept(targets(sets_[j]->name, "set"), n, "set '" + sets_[j]->name + "'");
  return accepted;
}

Scheduler::StageGraph Scheduler::stage_graph(int st, const Matrix& reach, const IndexPairs& accepted) {
  std::vector<std::size_t> members;  // system indices, registration order
  for (std::size_t i = 0; i < systems_.size(); ++i)
    if (static_cast<int>(systems_[i]->stage) == st) members.push_back(i);
  const std::size_t n = members.size();

  // edge[a][b]: a must finish before b starts (every ordered pair, transitively).
  Matrix edge(n, std::vector<char>(n, 0));
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b) edge[a][b] = reach[members[a]][members[b]];
  Matrix ordered = edge;  // kept transitive as ambiguities are ordered

  // Conflicting pairs with no order: report, then order them by registration.
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      if (ordered[a][b] || ordered[b][a]) continue;
      auto on = Access::conflicts(systems_[members[a]]->effective, systems_[members[b]]->effective);
      const bool sync = systems_[members[a]]->sync || systems_[members[b]]->sync;
      if (on.empty() && !sync) continue;
      if (!on.empty() && !accepted.count({std::min(members[a], members[b]), std::max(members[a], members[b])}))
        ambiguities_.push_back({systems_[members[a]]->name, systems_[members[b]]->name, on,
                                sets_of(systems_[members[a]]->name), sets_of(systems_[members[b]]->name)});
      edge[a][b] = 1;
      // Keep the closure exact: everything before a now precedes everything after b.
      for (std::size_t x = 0; x < n; ++x)
        if (x == a || ordered[x][a])
          for (std::size_t y = 0; y < n; ++y)
            if (y == b || ordered[b][y]) ordered[x][y] = 1;
    }

  // Topological order, ties broken by registration order (deterministic).
  StageGraph g;
  std::vector<std::size_t> indeg(n, 0);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      if (edge[a][b]) ++indeg[b];
  std::vector<std::size_t> pos(n);
  {
    std::set<std::size_t> ready;
    for (std::size_t k = 0; k < n; ++k)
      if (!indeg[k]) ready.insert(k);
    std::vector<std::size_t> left = indeg;
    while (!ready.empty()) {
      const std::size_t k = *ready.begin();
      ready.erase(ready.begin());
      pos[k] = g.order.size();
      g.order.push_back(k);
      for (std::size_t b = 0; b < n; ++b)
        if (edge[k][b] && --left[b] == 0) ready.insert(b);
    }
  }
  g.successors.assign(n, {});
  g.indegree.assign(n, 0);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      if (edge[a][b]) {
        g.successors[pos[a]].push_back(pos[b]);
        ++g.indegree[pos[b]];
      }
  for (auto& k : g.order) k = members[k];
  return g;
}

void Scheduler::throw_ambiguities() const {
  auto sets_note = [](const std::vector<std::string>& sets) {
    return sets.empty() ? std::string() : " (in " + sets.front() + ")";
  };
  std::ostringstream os;
  os << ambiguities_.size() << " ambiguous system order(s):";
  for (const auto& a : ambiguities_) {
    os << "\n  '" << a.first << "'" << sets_note(a.first_sets) << " and '" << a.second << "'"
       << sets_note(a.second_sets) << " both touch";
    for (const auto& t : a.on) os << ' ' << t;
    os << " (order them with .after/.before on the systems or their sets, or accept it with .ambiguous_with)";
  }
  throw Error(os.str());
}

void Scheduler::build() {
  ambiguities_.clear();
  const Matrix in_set = resolve_membership();
  const Matrix reach = reachability();
  const IndexPairs accepted = accepted_ambiguities(in_set);
  for (int st = 0; st < kStageCount; ++st) graphs_[st] = stage_graph(st, reach, accepted);
  if (options_.strict && !ambiguities_.empty()) throw_ambiguities();
  built_ = true;
}

std::vector<std::string> Scheduler::order(Stage s) const {
  std::vector<std::string> names;
  for (std::size_t i : graphs_[static_cast<int>(s)].order) names.push_back(systems_[i]->name);
  return names;
}

bool Scheduler::should_run(World& w, System& s) {
  if (!s.enabled) return false;
  for (std::size_t j : s.all_sets)
    if (!sets_[j]->enabled) return false;
  auto holds = [&](Condition& c) {
    SystemContext ctx(w, s.commands, *pool_, c.access, s.name, &s.locals);
    return c.test(ctx);
  };
  for (Condition& c : s.conditions)
    if (!holds(c)) return false;
  for (std::size_t j : s.all_sets)
    for (Condition& c : sets_[j]->conditions)
      if (!holds(c)) return false;
  return true;
}

void Scheduler::run_one(World& w, System& s) {
  try {
    if (!should_run(w, s)) {
      s.stats.skipped++;
      return;
    }
    SystemContext ctx(w, s.commands, *pool_, s.access, s.name, &s.locals);
    const auto t0 = std::chrono::steady_clock::now();
    s.run(ctx);
    if (s.sync) s.commands.apply(w);  // nothing else of the stage is running now
    const auto ns = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
    s.stats.calls++;
    s.stats.total_ns += ns;
    s.stats.last_ns = ns;
    s.stats.max_ns = std::max(s.stats.max_ns, ns);
  } catch (const SystemError&) {
    throw;  // a nested scheduler's system: it is named already
  } catch (const std::exception& e) {
    throw SystemError(s.name, stage_name(s.stage), e.what(), std::current_exception());
  } catch (...) {
    throw SystemError(s.name, stage_name(s.stage), "unknown exception", std::current_exception());
  }
}

struct Scheduler::StageFailure {
  std::mutex mutex;              // systems may fail on several threads at once
  std::size_t first = SIZE_MAX;  // position in the stage's order
  std::exception_ptr error;

  // In a catch block: keeps the exception if position k is the first to fail.
  void record(std::size_t k) {
    std::lock_guard lock(mutex);
    if (k < first) {
      first = k;
      error = std::current_exception();
    }
  }
};

bool Scheduler::run_unless_poisoned(World& w, std::size_t k, System& sys, bool poisoned, StageFailure& failure) {
  if (poisoned) {
    sys.stats.skipped++;
    return false;
  }
  try {
    run_one(w, sys);
  } catch (...) {
    failure.record(k);
    return false;
  }
  return true;
}

void Scheduler::run_serial(World& w, const StageGraph& g, StageFailure& failure) {
  const std::size_t n = g.order.size();
  std::vector<char> poisoned(n, 0);
  for (std::size_t k = 0; k < n; ++k)
    if (!run_unless_poisoned(w, k, *systems_[g.order[k]], poisoned[k] != 0, failure))
      for (std::size_t s : g.successors[k]) poisoned[s] = 1;
}

void Scheduler::run_parallel(World& w, const StageGraph& g, StageFailure& failure) {
  const std::size_t n = g.order.size();
  // Dependency counting: a system is submitted when its last predecessor ends.
  struct Run {
    std::vector<std::atomic<std::size_t>> left;
    std::vector<std::atomic<char>> poisoned;
    std::atomic<std::size_t> done{0};
    std::mutex main_mutex;
    std::vector<std::size_t> main_ready;  // ready systems that must run on this thread
    explicit Run(std::size_t m) : left(m), poisoned(m) {}
  } run(n);
  for (std::size_t k = 0; k < n; ++k) {
    run.left[k].store(g.indegree[k]);
    run.poisoned[k].store(0);
  }
  std::function<void(std::size_t)> execute;
  std::function<void(std::size_t)> start = [&](std::size_t k) {
    if (systems_[g.order[k]]->main_thread) {
      {
        std::lock_guard lock(run.main_mutex);
        run.main_ready.push_back(k);
      }
      pool_->notify();
      return;
    }
    pool_->submit([&, k] { execute(k); });
  };
  execute = [&](std::size_t k) {
    const bool failed = !run_unless_poisoned(w, k, *systems_[g.order[k]], run.poisoned[k].load() != 0, failure);
    for (std::size_t s : g.successors[k]) {
      if (failed) run.poisoned[s].store(1);
      if (run.left[s].fetch_sub(1) == 1) start(s);
    }
    // The last count lets the caller return and destroy `run` and this very
    // closure: after it, touch only locals (and the pool, which outlives both).
    ThreadPool* const pool = pool_.get();
    std::atomic<std::size_t>& done = run.done;
    const std::size_t total = n;
    if (done.fetch_add(1) + 1 == total) pool->notify();
  };
  for (std::size_t k = 0; k < n; ++k)
    if (g.indegree[k] == 0) start(k);
  auto main_pending = [&] {
    std::lock_guard lock(run.main_mutex);
    return !run.main_ready.empty();
  };
  while (run.done.load() != n) {
    pool_->help_until([&] { return run.done.load() == n || main_pending(); });
    std::vector<std::size_t> mine;
    {
      std::lock_guard lock(run.main_mutex);
      mine.swap(run.main_ready);
    }
    for (std::size_t k : mine) execute(k);
  }
}

void Scheduler::run_stage(World& w, Stage st) {
  ensure_built();
  const StageGraph& g = graphs_[static_cast<int>(st)];
  const std::size_t n = g.order.size();
  if (n == 0) return;

  // A failed system poisons its successors (they are skipped, and poison theirs);
  // the first failure in the stage's order is the one reported.
  StageFailure failure;
  if (pool_->size() == 1 || n == 1)
    run_serial(w, g, failure);
  else
    run_parallel(w, g, failure);
  if (failure.error) {
    for (std::size_t k = 0; k < n; ++k) systems_[g.order[k]]->commands.clear();
    std::rethrow_exception(failure.error);
  }
  // The stage's sync point: deferred commands, in the stage's deterministic order.
  for (std::size_t k = 0; k < n; ++k) systems_[g.order[k]]->commands.apply(w);
}

FrameReport Scheduler::frame(World& w, double real_dt) {
  if (!std::isfinite(real_dt) || real_dt < 0 || real_dt > 1e6)
    throw Error("Scheduler::frame: frame time must be a finite number of seconds in [0, 1e6]");
  ensure_built();
  update_events(w);
  Time* t = w.try_resource<Time>();
  if (!t) t = &w.emplace_resource<Time>();
  t->fixed_dt = options_.fixed_dt;
  t->frame_dt = real_dt;
  // The accumulator counts flicks (1/705,600,000 s): every common frame and
  // simulation rate (24, 25, 30, 48, 50, 60, 90, 100, 120, 144, 240 Hz) is a whole
  // number of them, so 240 frames of 1/120 s are exactly 120 steps of 1/60 s.
  constexpr double kFlicksPerSecond = 705'600'000.0;
  const auto fixed_flicks = static_cast<std::int64_t>(std::llround(options_.fixed_dt * kFlicksPerSecond));
  const auto frame_flicks = static_cast<std::int64_t>(std::llround(real_dt * kFlicksPerSecond));

  FrameReport rep;
  t->dt = real_dt;
  run_stage(w, Stage::Input);

  accumulator_flicks_ += frame_flicks;
  while (accumulator_flicks_ >= fixed_flicks) {
    if (rep.fixed_steps == options_.max_fixed_steps) {
      rep.dropped_steps = static_cast<int>(accumulator_flicks_ / fixed_flicks);
      accumulator_flicks_ %= fixed_flicks;
      break;
    }
    t = &w.resource<Time>();
    t->dt = options_.fixed_dt;
    run_stage(w, Stage::FixedUpdate);
    t = &w.resource<Time>();
    accumulator_flicks_ -= fixed_flicks;
    ++t->fixed_tick;
    t->sim_time = static_cast<double>(t->fixed_tick) * options_.fixed_dt;
    ++rep.fixed_steps;
  }
  rep.alpha = static_cast<double>(accumulator_flicks_) / static_cast<double>(fixed_flicks);
  t = &w.resource<Time>();
  t->alpha = rep.alpha;
  t->dt = real_dt;
  run_stage(w, Stage::Update);
  run_stage(w, Stage::Render);
  t = &w.resource<Time>();
  t->elapsed += real_dt;
  ++t->frame;
  return rep;
}

const SystemStats& Scheduler::stats(const std::string& name) const {
  for (const auto& s : systems_)
    if (s->name == name) return s->stats;
  throw Error("no system named '" + name + "'");
}

void Scheduler::reset_timings() {
  for (auto& s : systems_) s->stats = {};
}

void Scheduler::print_timings(std::ostream& os) const {
  std::uint64_t all = 0;
  std::size_t width = 6;
  for (const auto& s : systems_) {
    all += s->stats.total_ns;
    width = std::max(width, s->name.size());
  }
  const auto flags = os.flags();
  os << std::left << std::setw(static_cast<int>(width)) << "system"
     << "  " << std::setw(6) << "stage" << std::right << std::setw(9) << "calls" << std::setw(12) << "mean us"
     << std::setw(12) << "max us" << std::setw(12) << "total ms" << std::setw(8) << "share" << '\n';
  for (int st = 0; st < kStageCount; ++st)
    for (std::size_t i : graphs_[st].order) {
      const System& s = *systems_[i];
      const auto max_ns = static_cast<double>(s.stats.max_ns), total_ns = static_cast<double>(s.stats.total_ns);
      os << std::left << std::setw(static_cast<int>(width)) << s.name << "  " << std::setw(6) << stage_name(s.stage)
         << std::right << std::setw(9) << s.stats.calls << std::fixed << std::setprecision(2) << std::setw(12)
         << s.stats.mean_us() << std::setw(12) << max_ns / 1000.0 << std::setw(12) << total_ns / 1e6 << std::setw(7)
         << std::setprecision(1) << (all ? 100.0 * total_ns / static_cast<double>(all) : 0.0) << "%\n";
    }
  os.flags(flags);
}

}  // namespace simhuman::ecs
