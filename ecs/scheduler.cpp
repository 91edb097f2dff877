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
  return false;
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
  return on;
}

void SystemContext::require(AccessItem::Kind k, TypeId id, bool write, std::string_view type) const {
  if (!access_.allows(k, id, write))
    throw Error("system '" + std::string(name_) + "' " + (write ? "writes" : "reads") + " " +
                (k == AccessItem::Kind::Resource ? "resource " : "component ") + std::string(type) +
                " without declaring it");
}

// ---- SystemBuilder -------------------------------------------------------------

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
SystemBuilder& SystemBuilder::exclusive() {
  access().exclusive = true;
  return *this;
}

// ---- Scheduler -----------------------------------------------------------------

const char* stage_name(Stage s) {
  switch (s) {
    case Stage::Input: return "input";
    case Stage::FixedUpdate: return "fixed";
    case Stage::Update: return "update";
    case Stage::Render: return "render";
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
  for (const auto& o : systems_)
    if (o->name == s->name) throw Error("two systems are named '" + s->name + "'");
  systems_.push_back(std::move(s));
  built_ = false;
  return SystemBuilder(*this, systems_.size() - 1);
}

void Scheduler::ensure_built() {
  if (!built_) build();
}

void Scheduler::build() {
  ambiguities_.clear();
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < systems_.size(); ++i) by_name[systems_[i]->name] = i;

  for (int st = 0; st < kStageCount; ++st) {
    std::vector<std::size_t> members;  // system indices, registration order
    for (std::size_t i = 0; i < systems_.size(); ++i)
      if (static_cast<int>(systems_[i]->stage) == st) members.push_back(i);
    const std::size_t n = members.size();
    std::vector<std::size_t> local(systems_.size(), SIZE_MAX);
    for (std::size_t k = 0; k < n; ++k) local[members[k]] = k;

    // edge[a][b]: a must finish before b starts.
    std::vector<std::vector<char>> edge(n, std::vector<char>(n, 0));
    auto constraint = [&](std::size_t self, const std::string& other, bool self_first) {
      auto it = by_name.find(other);
      const System& me = *systems_[members[self]];
      if (it == by_name.end())
        throw Error("system '" + me.name + "' is ordered " + (self_first ? "before" : "after") +
                    " unknown system '" + other + "'");
      const System& them = *systems_[it->second];
      if (them.stage != me.stage) {
        // Across stages the stage order decides; reject a constraint that contradicts it.
        const bool them_earlier = static_cast<int>(them.stage) < static_cast<int>(me.stage);
        if (self_first == them_earlier)
          throw Error("system '" + me.name + "' (" + stage_name(me.stage) + ") cannot run " +
                      (self_first ? "before" : "after") + " '" + other + "' (" + stage_name(them.stage) + ")");
        return;
      }
      const std::size_t o = local[it->second];
      if (self_first)
        edge[self][o] = 1;
      else
        edge[o][self] = 1;
    };
    for (std::size_t k = 0; k < n; ++k) {
      for (const auto& a : systems_[members[k]]->after) constraint(k, a, false);
      for (const auto& b : systems_[members[k]]->before) constraint(k, b, true);
    }

    // Reachability (transitive closure); n is small (tens of systems).
    auto closure = [&] {
      std::vector<std::vector<char>> r = edge;
      for (std::size_t m = 0; m < n; ++m)
        for (std::size_t a = 0; a < n; ++a)
          if (r[a][m])
            for (std::size_t b = 0; b < n; ++b)
              if (r[m][b]) r[a][b] = 1;
      return r;
    };
    auto reach = closure();
    for (std::size_t k = 0; k < n; ++k)
      if (reach[k][k]) {
        std::string cycle;
        for (std::size_t j = 0; j < n; ++j)
          if (reach[k][j] && reach[j][k]) cycle += (cycle.empty() ? "" : ", ") + systems_[members[j]]->name;
        throw Error(std::string("ordering cycle in stage ") + stage_name(static_cast<Stage>(st)) +
                    " among: " + cycle);
      }

    // Conflicting pairs with no order: report, then order them by registration.
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) {
        if (reach[a][b] || reach[b][a]) continue;
        auto on = Access::conflicts(systems_[members[a]]->access, systems_[members[b]]->access);
        if (on.empty()) continue;
        ambiguities_.push_back({systems_[members[a]]->name, systems_[members[b]]->name, on});
        edge[a][b] = 1;
        // Keep the closure exact: everything before a now precedes everything after b.
        for (std::size_t x = 0; x < n; ++x)
          if (x == a || reach[x][a])
            for (std::size_t y = 0; y < n; ++y)
              if (y == b || reach[b][y]) reach[x][y] = 1;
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
    graphs_[st] = std::move(g);
  }

  if (options_.strict && !ambiguities_.empty()) {
    std::ostringstream os;
    os << ambiguities_.size() << " ambiguous system order(s):";
    for (const auto& a : ambiguities_) {
      os << "\n  '" << a.first << "' and '" << a.second << "' both touch";
      for (const auto& t : a.on) os << ' ' << t;
      os << " (add .after/.before)";
    }
    throw Error(os.str());
  }
  built_ = true;
}

std::vector<std::string> Scheduler::order(Stage s) const {
  std::vector<std::string> names;
  for (std::size_t i : graphs_[static_cast<int>(s)].order) names.push_back(systems_[i]->name);
  return names;
}

void Scheduler::run_one(World& w, System& s) {
  SystemContext ctx(w, s.commands, *pool_, s.access, s.name);
  const auto t0 = std::chrono::steady_clock::now();
  s.run(ctx);
  const auto ns = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
  s.stats.calls++;
  s.stats.total_ns += ns;
  s.stats.last_ns = ns;
  s.stats.max_ns = std::max(s.stats.max_ns, ns);
}

void Scheduler::run_stage(World& w, Stage st) {
  ensure_built();
  const StageGraph& g = graphs_[static_cast<int>(st)];
  const std::size_t n = g.order.size();
  if (n == 0) return;

  if (pool_->size() == 1 || n == 1) {
    for (std::size_t k = 0; k < n; ++k) run_one(w, *systems_[g.order[k]]);
  } else {
    // Dependency counting: a system is submitted when its last predecessor ends.
    struct Run {
      std::vector<std::atomic<std::size_t>> left;
      std::atomic<std::size_t> done{0};
      std::exception_ptr error;
      std::mutex error_mutex;
      explicit Run(std::size_t m) : left(m) {}
    } run(n);
    for (std::size_t k = 0; k < n; ++k) run.left[k].store(g.indegree[k]);
    std::function<void(std::size_t)> start = [&](std::size_t k) {
      pool_->submit([&, k] {
        try {
          run_one(w, *systems_[g.order[k]]);
        } catch (...) {
          std::lock_guard lock(run.error_mutex);
          if (!run.error) run.error = std::current_exception();
        }
        for (std::size_t s : g.successors[k])
          if (run.left[s].fetch_sub(1) == 1) start(s);
        if (run.done.fetch_add(1) + 1 == n) pool_->notify();
      });
    };
    for (std::size_t k = 0; k < n; ++k)
      if (g.indegree[k] == 0) start(k);
    pool_->help_until([&] { return run.done.load() == n; });
    if (run.error) {
      for (std::size_t k = 0; k < n; ++k) systems_[g.order[k]]->commands.clear();
      std::rethrow_exception(run.error);
    }
  }
  // The stage's sync point: deferred commands, in the stage's deterministic order.
  for (std::size_t k = 0; k < n; ++k) systems_[g.order[k]]->commands.apply(w);
}

FrameReport Scheduler::frame(World& w, double real_dt) {
  if (!std::isfinite(real_dt) || real_dt < 0 || real_dt > 1e6)
    throw Error("Scheduler::frame: frame time must be a finite number of seconds in [0, 1e6]");
  ensure_built();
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
  os << std::left << std::setw(static_cast<int>(width)) << "system" << "  " << std::setw(6) << "stage"
     << std::right << std::setw(9) << "calls" << std::setw(12) << "mean us" << std::setw(12) << "max us"
     << std::setw(12) << "total ms" << std::setw(8) << "share" << '\n';
  for (int st = 0; st < kStageCount; ++st)
    for (std::size_t i : graphs_[st].order) {
      const System& s = *systems_[i];
      os << std::left << std::setw(static_cast<int>(width)) << s.name << "  " << std::setw(6)
         << stage_name(s.stage) << std::right << std::setw(9) << s.stats.calls << std::fixed
         << std::setprecision(2) << std::setw(12) << s.stats.mean_us() << std::setw(12)
         << s.stats.max_ns / 1000.0 << std::setw(12) << s.stats.total_ns / 1e6 << std::setw(7)
         << std::setprecision(1) << (all ? 100.0 * s.stats.total_ns / all : 0.0) << "%\n";
    }
  os.flags(flags);
}

}  // namespace simhuman::ecs
