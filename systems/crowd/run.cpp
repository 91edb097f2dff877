// A crowd scene run end to end (see run.hpp).
#include "systems/crowd/run.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "components/joint.hpp"
#include "ecs/hash.hpp"
#include "systems/plugins.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"

namespace simhuman::crowd {

namespace {

std::string scene_name(const io::Scene& s) { return s.file.empty() ? std::string("scene") : s.file.string(); }

// For each region, whether its first person can reach where it is going.
void check_reachable(const CrowdScene& s, const std::vector<Placement>& people, std::vector<std::string>& out) {
  const FloorPlan& plan = *s.plan;
  NavQuery q(*s.navmesh);
  std::vector<bool> seen(plan.regions.size(), false);
  for (std::size_t i = 0; i < people.size(); ++i) {
    const Placement& p = people[i];
    if (seen[p.region]) continue;
    seen[p.region] = true;
    const PlanRegion& r = plan.regions[p.region];
    std::string where;
    bool ok = false;
    const int gi = r.goal.empty() ? -1 : find_named(plan.goals, r.goal);
    const PlanGoal* g = gi >= 0 ? &plan.goals[static_cast<std::size_t>(gi)] : nullptr;
    if (g && !g->waypoints.empty()) {
      const auto path = q.find_path(p.position, g->waypoints.front());
      ok = path && path->reached;
      where = "goal '" + g->name + "'";
    } else {
      ok = q.path_to_nearest_exit(p.position).has_value();
      where = "any exit";
    }
    if (!ok)
      out.push_back("region '" + r.name + "': person " + std::to_string(i) + " at (" + std::to_string(p.position.x) +
                    ", " + std::to_string(p.position.y) + ") has no path to " + where);
  }
}

// Everything a run's people are made from: the templates, every placement, the
// seed. A checkpoint of another scene (or seed, or body set) differs here.
std::uint64_t fingerprint_of(const std::vector<BodyTemplate>& templates, const std::vector<Placement>& placed,
                             std::uint64_t seed) {
  ecs::Hasher h;
  h.u64(seed);
  h.u64(templates.size());
  for (const BodyTemplate& t : templates) {
    h.u64(t.body->model.joints.size());
    h.bytes(&t.stature, sizeof t.stature);
    h.bytes(&t.radius, sizeof t.radius);
  }
  h.u64(placed.size());
  for (const Placement& p : placed) {
    h.bytes(&p.position, sizeof p.position);
    h.u64((std::uint64_t{p.region} << 16) | p.body);
    h.bytes(&p.free_speed, sizeof p.free_speed);
    h.bytes(&p.start_time, sizeof p.start_time);
  }
  return h.value();
}

// Statistics shaped like `s` (the same exits, lines, areas and samples) with every
// count, time and depth at zero: a process's share of a resumed run, whose first
// process holds the totals so far.
CrowdStats zeroed_like(const CrowdStats& s) {
  CrowdStats z;
  z.exits.resize(s.exits.size());
  z.line_crossings.assign(s.line_crossings.size(), 0);
  z.areas = s.areas;
  for (auto& a : z.areas)
    for (AreaSample& x : a) x = AreaSample{x.time, 0, 0, 0};
  z.inside = s.inside;
  for (auto& i : z.inside) i.second = 0;
  z.density = s.density;
  std::fill(z.density.person_seconds.begin(), z.density.person_seconds.end(), 0.0f);
  z.last_sample = s.last_sample;
  z.ticks = s.ticks;
  return z;
}

}  // namespace

CrowdSettings crowd_settings(const io::SceneCrowd& c) {
  CrowdSettings s;
  s.orca.neighbour_distance = c.neighbour_distance;
  s.orca.max_neighbours = c.max_neighbours;
  s.orca.time_horizon = c.time_horizon;
  s.orca.obstacle_time_horizon = c.obstacle_time_horizon;
  s.orca.density_radius = c.density_radius;
  s.agent_radius = c.agent_radius;
  return s;
}

CrowdRun::CrowdRun(const io::Scene& scene, const CrowdRunOptions& o)
    : app_(ecs::Scheduler::Options{.threads = o.threads, .fixed_dt = o.fixed_dt}) {
  const std::string name = scene_name(scene);
  name_ = name;
  fixed_dt_ = o.fixed_dt;
  if (scene.plan.regions.empty()) throw CrowdError(name + ": no crowd: the plan has no regions to spawn people in");
  const std::uint64_t seed = o.seed.value_or(scene.crowd.seed);
  seed_ = seed;
  try {
    templates_ = make_templates({.seed = seed,
                                 .templates = scene.crowd.body_templates,
                                 .reduced = o.reduced_bodies,
                                 .fingers = scene.crowd.fingers});
    for (const io::SceneCrowd::Model& m : scene.crowd.models)
      templates_.push_back(template_from_file(m.file, m.female));
    const CrowdSettings settings = crowd_settings(scene.crowd);
    placements_ = place_people(scene.plan, templates_, seed, settings.agent_radius);
    const std::vector<Placement>& placed = placements_;
    auto plan = std::make_shared<const FloorPlan>(scene.plan);
    app_.add_plugin<systems::LocomotionPlugin>();
    app_.add_plugin<systems::PosingPlugin>();
    app_.add_plugin<CrowdPlugin>();
    CrowdScene& cs = app_.world().emplace_resource<CrowdScene>(make_crowd_scene(plan, settings));
    check_reachable(cs, placed, warnings_);
    const bool walkers = o.walkers.value_or(scene.crowd.locomotion == io::SceneCrowd::Locomotion::walker);
    fingerprint_ = fingerprint_of(templates_, placed, seed);
    walkers_ = walkers;
    people_.assign(placed.size(), ecs::null_entity);
    if (o.resume)
      resume_from(*o.resume, o);
    else
      spawn_selected(o);
  } catch (const CrowdError& e) {
    throw CrowdError(name + ": " + e.what());
  } catch (const NavMeshError& e) {
    throw NavMeshError(name + ": " + e.what());
  }
}

CrowdRun::~CrowdRun() = default;

void CrowdRun::spawn_selected(const CrowdRunOptions& o) {
  std::vector<std::uint32_t> only;
  if (o.select) {
    only = o.select(placements_);
    for (const std::uint32_t id : only)
      if (id >= placements_.size())
        throw CrowdError("the selection names person " + std::to_string(id) + " of " +
                         std::to_string(placements_.size()));
  }
  // A selection of nobody spawns nobody (spawn_people's empty `only` means everyone).
  const std::vector<ecs::Entity> spawned = o.select && only.empty()
                                               ? std::vector<ecs::Entity>{}
                                               : spawn_people(app_.world(), *scene().plan, templates_, placements_,
                                                              {.walkers = walkers_, .only = only});
  for (std::size_t k = 0; k < spawned.size(); ++k) people_[o.select ? only[k] : k] = spawned[k];
  app_.world().resource<CrowdStats>().people = static_cast<std::uint32_t>(spawned.size());
}

void CrowdRun::resume_from(const Checkpoint& c, const CrowdRunOptions& o) {
  const std::string what = name_ + ": the checkpoint of " + c.scene + " at " + std::to_string(c.time()) + " s";
  if (c.fingerprint != fingerprint_)
    throw CheckpointError(what + " was written for another scene, seed or set of bodies");
  if (c.walkers != walkers_)
    throw CheckpointError(what + " moves its people " + (c.walkers ? "as walkers" : "as points") + ", this run " +
                          (walkers_ ? "as walkers" : "as points"));
  const double dt = app_.scheduler().options().fixed_dt;
  if (c.fixed_dt != dt)
    throw CheckpointError(what + " ticks every " + std::to_string(c.fixed_dt) + " s, this run every " +
                          std::to_string(dt) + " s");
  // The plan as its events left it, tick by tick as the run went.
  CrowdScene& cs = app_.world().resource<CrowdScene>();
  for (std::uint64_t k = 0; k < c.fixed_tick; ++k) advance_plan(cs, static_cast<double>(k) * dt);
  ecs::World& w = app_.world();
  ecs::Time& t = w.has_resource<ecs::Time>() ? w.resource<ecs::Time>() : w.emplace_resource<ecs::Time>();
  t.fixed_dt = dt;
  t.fixed_tick = c.fixed_tick;
  t.sim_time = c.time();
  t.frame = c.frame;
  t.elapsed = c.elapsed;
  CrowdStats& st = w.resource<CrowdStats>();
  st = o.resume_stats ? c.stats : zeroed_like(c.stats);
  // Who is here: as spawning selects from the placements, but where people are now.
  std::vector<Placement> now(c.ids.size());
  for (std::size_t k = 0; k < c.ids.size(); ++k) {
    if (c.ids[k] >= placements_.size())
      throw CheckpointError(what + " holds person " + std::to_string(c.ids[k]) + " of " +
                            std::to_string(placements_.size()));
    now[k] = placements_[c.ids[k]];
    now[k].position = c.positions[k];
  }
  std::vector<std::uint32_t> pick;
  if (o.select)
    pick = o.select(now);
  else
    for (std::uint32_t k = 0; k < now.size(); ++k) pick.push_back(k);
  for (const std::uint32_t k : pick) {
    if (k >= c.records.size()) throw CrowdError("the selection names checkpoint person " + std::to_string(k));
    ByteReader in(c.records[k], what + ", person " + std::to_string(c.ids[k]));
    try {
      const ecs::Entity e = adopt(in);
      if (!in.done()) in.fail(std::to_string(in.left()) + " bytes after the person's state");
      if (w.get<CrowdMember>(e).id != c.ids[k])
        in.fail("the record is of person " + std::to_string(w.get<CrowdMember>(e).id));
    } catch (const PersonStateError& e) {
      throw CheckpointError(e.what());
    }
  }
}

std::vector<PersonPose> CrowdRun::poses() const {
  std::vector<PersonPose> out;
  const ecs::World& w = app_.world();
  for (std::uint32_t id = 0; id < people_.size(); ++id) {
    const ecs::Entity e = people_[id];
    if (e == ecs::null_entity || !w.alive(e)) continue;
    if (w.get<CrowdMember>(e).phase == CrowdPhase::left) continue;
    PersonPose p{id, w.get<RootTransform>(e), {}};
    for (const ecs::Entity j : w.get<Person>(e).joints) p.angles.push_back(w.get<Joint>(j).angles);
    out.push_back(std::move(p));
  }
  return out;
}

void CrowdRun::show(std::span<const PersonPose> poses, std::uint64_t tick) {
  ecs::World& w = app_.world();
  CrowdScene& cs = w.resource<CrowdScene>();
  for (; shown_tick_ < tick; ++shown_tick_) advance_plan(cs, static_cast<double>(shown_tick_) * fixed_dt_);
  ecs::Time& t = w.has_resource<ecs::Time>() ? w.resource<ecs::Time>() : w.emplace_resource<ecs::Time>();
  t.fixed_tick = tick;
  t.sim_time = static_cast<double>(tick) * fixed_dt_;
  std::vector<char> seen(people_.size(), 0);
  for (const PersonPose& p : poses) {
    if (p.id >= people_.size())
      throw CrowdError("show: person " + std::to_string(p.id) + " of " + std::to_string(people_.size()));
    const BodyTemplate& tp = templates_[placements_[p.id].body];
    if (p.angles.size() != tp.body->model.joints.size())
      throw CrowdError("show: person " + std::to_string(p.id) + " posed with " + std::to_string(p.angles.size()) +
                       " joints, its body has " + std::to_string(tp.body->model.joints.size()));
    seen[p.id] = 1;
    ecs::Entity& e = people_[p.id];
    if (e == ecs::null_entity || !w.alive(e)) {
      e = systems::spawn_person(w, tp.body, p.root);
      systems::attach_skeleton(w, e);
    }
    w.get<RootTransform>(e) = p.root;
    const Person& person = w.get<Person>(e);
    for (std::size_t j = 0; j < p.angles.size(); ++j) w.get<Joint>(person.joints[j]).angles = p.angles[j];
    systems::update_skeleton(w, e);
  }
  for (std::uint32_t id = 0; id < people_.size(); ++id)
    if (!seen[id] && people_[id] != ecs::null_entity) {
      if (w.alive(people_[id])) w.destroy(people_[id]);
      people_[id] = ecs::null_entity;
    }
}

Checkpoint CrowdRun::checkpoint() const {
  Checkpoint c;
  c.scene = name_;
  c.fingerprint = fingerprint_;
  c.seed = seed_;
  c.walkers = walkers_;
  c.fixed_dt = fixed_dt_;
  const ecs::World& w = app_.world();
  if (w.has_resource<ecs::Time>()) {
    const ecs::Time& t = w.resource<ecs::Time>();
    c.fixed_tick = t.fixed_tick;
    c.frame = t.frame;
    c.elapsed = t.elapsed;
  }
  c.stats = stats();
  for (std::uint32_t id = 0; id < people_.size(); ++id) {
    const ecs::Entity e = people_[id];
    if (e == ecs::null_entity || !w.alive(e)) continue;
    ByteWriter rec;
    write_person(w, e, placements_[id].body, rec);
    c.ids.push_back(id);
    c.positions.push_back(w.get<CrowdMotion>(e).position);
    c.records.push_back(std::move(rec.bytes()));
  }
  return c;
}

void CrowdRun::step() { app_.run_for(app_.scheduler().options().fixed_dt); }

void CrowdRun::run_for(double seconds, const std::function<void(double, std::size_t)>& progress) {
  const double dt = app_.scheduler().options().fixed_dt;
  const auto ticks = static_cast<long>(std::llround(seconds / dt));
  const long per_second = std::max(1L, std::lround(1.0 / dt));
  for (long i = 0; i < ticks; ++i) {
    step();
    if (progress && (i + 1) % per_second == 0) progress(time(), remaining());
    if (moving() == 0) break;
  }
}

const CrowdStats& CrowdRun::stats() const { return app_.world().resource<CrowdStats>(); }
const CrowdScene& CrowdRun::scene() const { return app_.world().resource<CrowdScene>(); }
double CrowdRun::time() const {
  const ecs::World& w = app_.world();
  return w.has_resource<ecs::Time>() ? w.resource<ecs::Time>().sim_time : 0.0;
}
std::size_t CrowdRun::remaining() const { return app_.world().count<CrowdMember>(); }
std::size_t CrowdRun::moving() const {
  std::size_t n = 0;
  app_.world().each<const CrowdMember>([&](const CrowdMember& m) {
    if (m.phase == CrowdPhase::moving || m.phase == CrowdPhase::waiting) ++n;
  });
  return n;
}

ecs::Entity CrowdRun::adopt(ByteReader& record) {
  const ecs::Entity e = read_person(app_.world(), record, templates_);
  const std::uint32_t id = app_.world().get<CrowdMember>(e).id;
  if (id >= people_.size() || people_[id] != ecs::null_entity) {
    app_.world().destroy(e);
    record.fail("person " + std::to_string(id) + (id >= people_.size() ? " is not in this scene" : " is here already"));
  }
  people_[id] = e;
  return e;
}

void CrowdRun::release(std::uint32_t id, ByteWriter& record) {
  if (id >= people_.size() || people_[id] == ecs::null_entity)
    throw CrowdError("release: person " + std::to_string(id) + " is not here");
  write_person(app_.world(), people_[id], placements_[id].body, record);
  app_.world().destroy(people_[id]);
  people_[id] = ecs::null_entity;
}

std::vector<std::pair<std::uint32_t, std::uint64_t>> CrowdRun::person_hashes() const {
  std::vector<std::pair<std::uint32_t, std::uint64_t>> out;
  const ecs::World& w = app_.world();
  for (std::uint32_t id = 0; id < people_.size(); ++id)
    if (people_[id] != ecs::null_entity && w.alive(people_[id]))
      out.emplace_back(id, person_state_hash(w, people_[id], placements_[id].body));
  return out;
}

std::uint64_t people_hash(std::vector<std::pair<std::uint32_t, std::uint64_t>> hashes, const CrowdStats& st) {
  std::sort(hashes.begin(), hashes.end());
  ecs::Hasher h;
  h.u64(hashes.size());
  for (const auto& [id, v] : hashes) {
    h.u64(id);
    h.u64(v);
  }
  h.u64(st.left);
  h.u64(st.arrived);
  for (const ExitCount& e : st.exits) {
    h.u64(e.count);
    h.u64(std::bit_cast<std::uint64_t>(e.first));
    h.u64(std::bit_cast<std::uint64_t>(e.last));
  }
  std::vector<double> travel = st.travel_times;
  std::sort(travel.begin(), travel.end());
  for (const double t : travel) h.u64(std::bit_cast<std::uint64_t>(t));
  return h.value();
}

std::uint64_t CrowdRun::world_hash() const {
  std::uint64_t h = app_.world().hash<CrowdMember, CrowdMotion, RequestedVelocity, RootTransform, Joint>();
  // splitmix64's finaliser over each value in turn.
  auto mix = [&h](std::uint64_t v) {
    h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h ^= h >> 30;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 27;
    h *= 0x94D049BB133111EBull;
    h ^= h >> 31;
  };
  auto bits = [](double d) { return std::bit_cast<std::uint64_t>(d); };
  const CrowdStats& st = stats();
  for (const std::uint64_t v : {std::uint64_t{st.people}, std::uint64_t{st.left}, std::uint64_t{st.arrived},
                                st.overlaps_deeper_than_1cm, st.inside_walls, st.ticks})
    mix(v);
  for (const ExitCount& e : st.exits) {
    mix(e.count);
    mix(bits(e.first));
    mix(bits(e.last));
  }
  for (const std::uint32_t c : st.line_crossings) mix(c);
  for (const double t : st.travel_times) mix(bits(t));
  return h;
}

}  // namespace simhuman::crowd
