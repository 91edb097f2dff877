// One crowd over several processes (see distributed.hpp).
#include "systems/crowd/distributed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_set>

#include "components/crowd.hpp"
#include "components/walk.hpp"
#include "ecs/resources.hpp"

namespace simhuman::crowd {

static_assert(sizeof(Ghost) == 24 && std::is_trivially_copyable_v<Ghost>, "a Ghost travels as its 24 bytes");

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The people here still on the plan, as ghosts.
std::vector<Ghost> ghosts_of(const ecs::World& w) {
  std::vector<Ghost> out;
  w.each<const CrowdMember, const CrowdMotion>([&](const CrowdMember& m, const CrowdMotion& mo) {
    if (m.phase != CrowdPhase::left) out.push_back({m.id, mo.position, mo.velocity, m.radius});
  });
  return out;
}

}  // namespace

float halo_width(const CrowdSettings& s, float max_speed) {
  // crowd.avoid: ORCA's neighbours within neighbour_distance; the walker brake's
  // sweep, its present motion over brake_time plus 2 m (walkers' sensed speed can
  // run a little over their free speed: half as much again is allowed), and the
  // room ahead, 1.5 m plus 2 m; the density disc, half its radius ahead plus the
  // radius. crowd.measure: two bodies' radii, under a metre.
  const float brake = 2.0f + s.brake_time * 1.5f * std::max(max_speed, 0.0f);
  return std::max({s.orca.neighbour_distance, brake, 3.5f, 1.5f * s.orca.density_radius, 1.0f}) + 0.25f;
}

DistributedCrowd::DistributedCrowd(const io::Scene& scene, Comm& comm, const DistributedOptions& o)
    : comm_(&comm), options_(o) {
  const int me = comm.rank(), n = comm.size();
  CrowdRunOptions ro = o.run;
  ro.resume = o.resume;
  ro.resume_stats = me == 0;
  ro.select = [this, me, n](std::span<const Placement> placed) {
    std::vector<glm::vec2> at;
    at.reserve(placed.size());
    for (const Placement& p : placed) at.push_back(p.position);
    decomposition_ = Decomposition::bisect(at, n);
    std::vector<std::uint32_t> mine;
    for (std::size_t i = 0; i < placed.size(); ++i)
      if (decomposition_.owner(placed[i].position) == me) mine.push_back(static_cast<std::uint32_t>(i));
    return mine;
  };
  run_ = std::make_unique<CrowdRun>(scene, ro);
  float fastest = 0;
  for (const Placement& p : run_->placements()) fastest = std::max(fastest, p.free_speed);
  halo_ = halo_width(run_->scene().settings, fastest);
  find_neighbours();
  ecs::World& w = run_->world();
  w.emplace_resource<CrowdGhosts>();
  w.emplace_resource<HaloLink>(
      HaloLink{[this](std::span<const Ghost> mine, CrowdGhosts& g) { exchange_ghosts(mine, g); }});
  // The first tick's avoidance needs the others where they were spawned.
  exchange_ghosts(ghosts_of(w), w.resource<CrowdGhosts>());
  const std::vector<std::uint64_t> counts = people_per_process();
  balance_.initial = balance_.worst = balance_.last = imbalance(counts);
  next_balance_ = run_->time() + o.rebalance_interval;
}

DistributedCrowd::~DistributedCrowd() = default;

void DistributedCrowd::find_neighbours() {
  // A metre beyond the halo: people cross a border a few centimetres a tick, and
  // the ghosts of one who has just crossed (it moves at the end of the tick) must
  // still reach every process within the halo of it.
  const int me = comm_->rank();
  const Region& mine = decomposition_.regions()[static_cast<std::size_t>(me)];
  neighbours_.clear();
  for (int r = 0; r < comm_->size(); ++r) {
    if (r == me) continue;
    const Region& g = decomposition_.regions()[static_cast<std::size_t>(r)];
    const float dx = std::max({g.lo.x - mine.hi.x, mine.lo.x - g.hi.x, 0.0f});
    const float dz = std::max({g.lo.y - mine.hi.y, mine.lo.y - g.hi.y, 0.0f});
    if (dx * dx + dz * dz < (halo_ + 1.0f) * (halo_ + 1.0f)) neighbours_.push_back(r);
  }
}

void DistributedCrowd::exchange_ghosts(std::span<const Ghost> mine, CrowdGhosts& ghosts) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = comm_->size();
  out_.assign(static_cast<std::size_t>(n), {});
  for (const Ghost& g : mine)
    for (const int r : neighbours_) {
      if (!(decomposition_.distance(r, g.position) < halo_)) continue;
      Bytes& b = out_[static_cast<std::size_t>(r)];
      const auto* p = reinterpret_cast<const std::byte*>(&g);
      b.insert(b.end(), p, p + sizeof(Ghost));
    }
  for (const Bytes& b : out_) counters_.halo_bytes += b.size();
  const std::vector<Bytes> in = comm_->exchange_among(out_, "the halo exchange", neighbours_);
  ghosts.people.clear();
  for (const int r : neighbours_) {
    const Bytes& b = in[static_cast<std::size_t>(r)];
    if (b.size() % sizeof(Ghost) != 0)
      throw CommError("halo exchange: process " + std::to_string(r) + " sent " + std::to_string(b.size()) +
                      " bytes, not a whole number of 24-byte ghosts");
    const std::size_t k = b.size() / sizeof(Ghost), at = ghosts.people.size();
    ghosts.people.resize(at + k);
    if (k) std::memcpy(ghosts.people.data() + at, b.data(), b.size());
  }
  counters_.ghosts += ghosts.people.size();
  counters_.halo_s += seconds_since(t0);
}

void DistributedCrowd::migrate(bool anywhere) {
  const auto t0 = std::chrono::steady_clock::now();
  const int me = comm_->rank(), n = comm_->size();
  ecs::World& w = run_->world();
  CrowdGhosts& ghosts = w.resource<CrowdGhosts>();
  std::vector<std::pair<std::uint32_t, int>> leaving;  // (id, process)
  std::vector<Ghost> as_ghosts;
  w.each<const CrowdMember, const CrowdMotion>([&](const CrowdMember& m, const CrowdMotion& mo) {
    if (m.phase == CrowdPhase::left) return;
    const int r = decomposition_.owner(mo.position);
    if (r == me) return;
    if (!anywhere && !std::binary_search(neighbours_.begin(), neighbours_.end(), r))
      throw CommError("migration: person " + std::to_string(m.id) + " went from process " + std::to_string(me) +
                      "'s region straight into process " + std::to_string(r) +
                      "'s, which is not a neighbour (it moved more than a metre in a tick)");
    leaving.emplace_back(m.id, r);
    // It stays a neighbour of the people here: a ghost from now on.
    if (decomposition_.distance(me, mo.position) < halo_)
      as_ghosts.push_back({m.id, mo.position, mo.velocity, m.radius});
  });
  std::sort(leaving.begin(), leaving.end());
  out_.assign(static_cast<std::size_t>(n), {});
  ByteWriter record;
  for (const auto& [id, r] : leaving) {
    record.clear();
    run_->release(id, record);
    Bytes& b = out_[static_cast<std::size_t>(r)];
    const auto size = static_cast<std::uint32_t>(record.bytes().size());
    const auto* p = reinterpret_cast<const std::byte*>(&size);
    b.insert(b.end(), p, p + sizeof size);
    b.insert(b.end(), record.bytes().begin(), record.bytes().end());
    counters_.migration_bytes += record.bytes().size();
  }
  counters_.migrations += leaving.size();
  ghosts.people.insert(ghosts.people.end(), as_ghosts.begin(), as_ghosts.end());
  const std::vector<Bytes> in = anywhere ? comm_->exchange(out_, "the migration")
                                         : comm_->exchange_among(out_, "the migration", neighbours_);
  std::unordered_set<std::uint32_t> arrived;
  for (int r = 0; r < n; ++r) {
    if (r == me) continue;
    const Bytes& b = in[static_cast<std::size_t>(r)];
    ByteReader all(b, "migration from process " + std::to_string(r));
    while (!all.done()) {
      const auto size = all.get<std::uint32_t>("a record's length");
      const std::size_t at = all.offset();  // before the take: argument order is unspecified
      const auto record = all.take(size, "a person's record");
      ByteReader one(record,
                     "migration from process " + std::to_string(r) + ", the record at byte " + std::to_string(at));
      const ecs::Entity e = run_->adopt(one);
      if (!one.done()) one.fail(std::to_string(one.left()) + " bytes after the person's state");
      arrived.insert(w.get<CrowdMember>(e).id);
    }
  }
  if (!arrived.empty()) std::erase_if(ghosts.people, [&](const Ghost& g) { return arrived.count(g.id) != 0; });
  counters_.migrate_s += seconds_since(t0);
}

void DistributedCrowd::rebalance() {
  const std::vector<std::uint64_t> counts = people_per_process();
  const double before = imbalance(counts);
  balance_.worst = std::max(balance_.worst, before);
  balance_.last = before;
  if (!(before > options_.rebalance_threshold)) return;
  // Everyone's position, the same on every process, in id order: the same cut everywhere.
  ByteWriter mine;
  for (const Ghost& g : ghosts_of(run_->world())) {
    mine.put(g.id);
    mine.put(g.position);
  }
  const std::vector<Bytes> all = comm_->all_gather(mine.bytes(), "the re-cut");
  std::vector<std::pair<std::uint32_t, glm::vec2>> everyone;
  for (std::size_t r = 0; r < all.size(); ++r) {
    ByteReader in(all[r], "re-cut positions from process " + std::to_string(r));
    while (!in.done()) {
      const auto id = in.get<std::uint32_t>("an id");
      everyone.emplace_back(id, in.get<glm::vec2>("a position"));
    }
  }
  std::sort(everyone.begin(), everyone.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<glm::vec2> at;
  at.reserve(everyone.size());
  for (const auto& e : everyone) at.push_back(e.second);
  decomposition_ = Decomposition::bisect(at, comm_->size());
  find_neighbours();
  migrate(true);
  ecs::World& w = run_->world();
  exchange_ghosts(ghosts_of(w), w.resource<CrowdGhosts>());
  const double after = imbalance(people_per_process());
  balance_.recuts.push_back({run_->time(), before, after});
  balance_.last = after;
  ++counters_.rebalances;
}

void DistributedCrowd::step() {
  run_->step();
  migrate();
  ++counters_.ticks;
  if (options_.rebalance_interval > 0 && run_->time() >= next_balance_ - 1e-9) {
    next_balance_ += options_.rebalance_interval;
    rebalance();
  }
}

void DistributedCrowd::run_for(double seconds, const std::function<void(double, std::size_t)>& progress,
                               const std::function<void()>& after_tick) {
  const double dt = run_->app().scheduler().options().fixed_dt;
  const auto ticks = static_cast<long>(std::llround(seconds / dt));
  const long per_second = std::max(1L, std::lround(1.0 / dt));
  for (long i = 0; i < ticks; ++i) {
    step();
    if (after_tick) after_tick();
    if (progress && (i + 1) % per_second == 0) progress(run_->time(), remaining());
    if (moving() == 0) break;
  }
}

std::size_t DistributedCrowd::remaining() {
  std::uint64_t v[1] = {run_->remaining()};
  comm_->sum(v, "counting the people on the plan");
  return static_cast<std::size_t>(v[0]);
}

std::size_t DistributedCrowd::moving() {
  std::uint64_t v[1] = {run_->moving()};
  comm_->sum(v, "counting the people still moving");
  return static_cast<std::size_t>(v[0]);
}

std::vector<std::uint64_t> DistributedCrowd::people_per_process() {
  std::vector<std::uint64_t> v(static_cast<std::size_t>(comm_->size()), 0);
  v[static_cast<std::size_t>(comm_->rank())] = run_->remaining();
  comm_->sum(v, "counting the people per process");
  return v;
}

std::vector<std::uint64_t> DistributedCrowd::neighbours_per_process() {
  std::vector<std::uint64_t> v(static_cast<std::size_t>(comm_->size()), 0);
  v[static_cast<std::size_t>(comm_->rank())] = neighbours_.size();
  comm_->sum(v, "counting the neighbours per process");
  return v;
}

std::uint64_t DistributedCrowd::people_hash() {
  ByteWriter mine;
  for (const auto& [id, h] : run_->person_hashes()) {
    mine.put(id);
    mine.put(h);
  }
  std::vector<std::pair<std::uint32_t, std::uint64_t>> all;
  const std::vector<Bytes> parts = comm_->all_gather(mine.bytes(), "the people's hashes");
  for (std::size_t r = 0; r < parts.size(); ++r) {
    ByteReader in(parts[r], "people's hashes from process " + std::to_string(r));
    while (!in.done()) {
      const auto id = in.get<std::uint32_t>("an id");
      all.emplace_back(id, in.get<std::uint64_t>("a hash"));
    }
  }
  return crowd::people_hash(std::move(all), stats());
}

CrowdStats DistributedCrowd::stats() {
  CrowdStats local = run_->stats();
  run_->world().each<const FootSkate>(
      [&](const FootSkate& f) { local.max_foot_skate = std::max(local.max_foot_skate, f.max); });
  ByteWriter mine;
  write_stats(local, mine);
  const std::vector<Bytes> parts = comm_->all_gather(mine.bytes(), "the statistics");
  std::vector<CrowdStats> all;
  for (std::size_t r = 0; r < parts.size(); ++r) {
    ByteReader in(parts[r], "statistics from process " + std::to_string(r));
    all.push_back(read_stats(in));
  }
  return merge_stats(all);
}

Checkpoint DistributedCrowd::checkpoint() {
  Checkpoint c = run_->checkpoint();
  c.stats = stats();
  // Every process's people to process 0, in one message each.
  ByteWriter mine;
  for (std::size_t k = 0; k < c.ids.size(); ++k) {
    mine.put(c.ids[k]);
    mine.put(c.positions[k]);
    mine.put(static_cast<std::uint32_t>(c.records[k].size()));
    mine.put_bytes(c.records[k]);
  }
  std::vector<Bytes> out(static_cast<std::size_t>(comm_->size()));
  out[0] = std::move(mine.bytes());
  const std::vector<Bytes> in = comm_->exchange(out, "gathering a checkpoint");
  c.ids.clear();
  c.positions.clear();
  c.records.clear();
  if (comm_->rank() != 0) return c;
  for (std::size_t r = 0; r < in.size(); ++r) {
    ByteReader b(in[r], "checkpoint people from process " + std::to_string(r));
    while (!b.done()) {
      c.ids.push_back(b.get<std::uint32_t>("an id"));
      c.positions.push_back(b.get<glm::vec2>("a position"));
      const auto size = b.get<std::uint32_t>("a record's length");
      const auto rec = b.take(size, "a record");
      c.records.emplace_back(rec.begin(), rec.end());
    }
  }
  // By id, whatever the split: the same crowd gives the same file.
  std::vector<std::size_t> order(c.ids.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.ids[a] < c.ids[b]; });
  Checkpoint sorted = c;
  for (std::size_t k = 0; k < order.size(); ++k) {
    sorted.ids[k] = c.ids[order[k]];
    sorted.positions[k] = c.positions[order[k]];
    sorted.records[k] = std::move(c.records[order[k]]);
  }
  return sorted;
}

std::vector<PersonPose> DistributedCrowd::gather_poses() {
  ByteWriter mine;
  for (const PersonPose& p : run_->poses()) {
    mine.put(p.id);
    mine.put(p.root.translation);
    mine.put(p.root.heading);
    mine.put_vector(p.angles);
  }
  ++counters_.draw_gathers;
  if (comm_->rank() != 0) counters_.draw_bytes += mine.bytes().size();
  std::vector<Bytes> out(static_cast<std::size_t>(comm_->size()));
  out[0] = std::move(mine.bytes());
  const std::vector<Bytes> in = comm_->exchange(out, "gathering the poses to draw");
  std::vector<PersonPose> all;
  if (comm_->rank() != 0) return all;
  for (std::size_t r = 0; r < in.size(); ++r) {
    ByteReader b(in[r], "poses from process " + std::to_string(r));
    while (!b.done()) {
      PersonPose p;
      p.id = b.get<std::uint32_t>("an id");
      p.root.translation = b.get_finite<glm::vec3>("a root");
      p.root.heading = b.get_finite<float>("a heading");
      p.angles = b.get_finite_vector<glm::vec3>("joint angles", 1024);
      all.push_back(std::move(p));
    }
  }
  std::sort(all.begin(), all.end(), [](const PersonPose& a, const PersonPose& b) { return a.id < b.id; });
  return all;
}

void DistributedCrowd::save(const std::filesystem::path& file) {
  const Checkpoint c = checkpoint();
  std::string error;
  if (comm_->rank() == 0) try {
      write_checkpoint(file, c);
    } catch (const CheckpointError& e) {
      error = e.what();
    }
  // Every process learns whether it worked, so all of them stop or none.
  std::uint64_t failed[1] = {error.empty() ? 0u : 1u};
  comm_->sum(failed, "confirming a checkpoint");
  if (failed[0]) throw CheckpointError(error.empty() ? "process 0 could not write " + file.string() : error);
}

DistributedCounters DistributedCrowd::totals() {
  DistributedCounters t = counters_;
  std::uint64_t v[] = {t.ghosts, t.halo_bytes, t.migrations, t.migration_bytes, t.draw_bytes};
  comm_->sum(v, "summing the counters");
  double s[] = {t.halo_s, t.migrate_s};
  comm_->max(s, "the slowest exchange");
  t.ghosts = v[0];
  t.halo_bytes = v[1];
  t.migrations = v[2];
  t.migration_bytes = v[3];
  t.draw_bytes = v[4];
  t.halo_s = s[0];
  t.migrate_s = s[1];
  return t;
}

// ---- statistics ------------------------------------------------------------------

CrowdStats merge_stats(std::span<const CrowdStats> parts) {
  CrowdStats m;
  if (parts.empty()) return m;
  m.density = parts[0].density;
  std::fill(m.density.person_seconds.begin(), m.density.person_seconds.end(), 0.0f);
  m.last_sample = parts[0].last_sample;
  std::vector<std::vector<double>> speed_sum;
  for (const CrowdStats& p : parts) {
    m.people += p.people;
    m.left += p.left;
    m.arrived += p.arrived;
    if (m.exits.size() < p.exits.size()) m.exits.resize(p.exits.size());
    for (std::size_t k = 0; k < p.exits.size(); ++k) {
      ExitCount& e = m.exits[k];
      const ExitCount& x = p.exits[k];
      e.count += x.count;
      if (x.first >= 0) e.first = e.first < 0 ? x.first : std::min(e.first, x.first);
      e.last = std::max(e.last, x.last);
    }
    if (m.line_crossings.size() < p.line_crossings.size()) m.line_crossings.resize(p.line_crossings.size());
    for (std::size_t l = 0; l < p.line_crossings.size(); ++l) m.line_crossings[l] += p.line_crossings[l];
    if (m.areas.size() < p.areas.size()) {
      m.areas.resize(p.areas.size());
      speed_sum.resize(p.areas.size());
    }
    for (std::size_t a = 0; a < p.areas.size(); ++a) {
      if (m.areas[a].size() < p.areas[a].size()) {
        m.areas[a].resize(p.areas[a].size());
        speed_sum[a].resize(p.areas[a].size(), 0.0);
      }
      for (std::size_t k = 0; k < p.areas[a].size(); ++k) {
        const AreaSample& x = p.areas[a][k];
        AreaSample& y = m.areas[a][k];
        y.time = x.time;
        y.people += x.people;
        y.density += x.density;
        speed_sum[a][k] += static_cast<double>(x.speed) * x.people;
      }
    }
    m.travel_times.insert(m.travel_times.end(), p.travel_times.begin(), p.travel_times.end());
    if (m.inside.size() < p.inside.size()) m.inside.resize(p.inside.size());
    for (std::size_t k = 0; k < p.inside.size(); ++k) {
      m.inside[k].first = p.inside[k].first;
      m.inside[k].second += p.inside[k].second;
    }
    m.overlaps_deeper_than_1cm += p.overlaps_deeper_than_1cm;
    m.max_overlap = std::max(m.max_overlap, p.max_overlap);
    m.inside_walls += p.inside_walls;
    m.max_wall_depth = std::max(m.max_wall_depth, p.max_wall_depth);
    m.max_foot_skate = std::max(m.max_foot_skate, p.max_foot_skate);
    m.skate_steps += p.skate_steps;
    if (p.density.person_seconds.size() == m.density.person_seconds.size())
      for (std::size_t c = 0; c < p.density.person_seconds.size(); ++c)
        m.density.person_seconds[c] += p.density.person_seconds[c];
    m.ticks = std::max(m.ticks, p.ticks);
    m.last_sample = std::max(m.last_sample, p.last_sample);
  }
  for (std::size_t a = 0; a < m.areas.size(); ++a)
    for (std::size_t k = 0; k < m.areas[a].size(); ++k) {
      AreaSample& y = m.areas[a][k];
      y.speed = y.people ? static_cast<float>(speed_sum[a][k] / y.people) : 0.0f;
    }
  std::sort(m.travel_times.begin(), m.travel_times.end());
  return m;
}

}  // namespace simhuman::crowd
