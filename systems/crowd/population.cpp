// Populating a crowd scene (see population.hpp).
#include "systems/crowd/population.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "components/crowd.hpp"
#include "ecs/resources.hpp"
#include "io/bodygen.hpp"
#include "io/model_file.hpp"
#include "systems/crowd/realise.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"
#include "systems/walk.hpp"

namespace simhuman::crowd {

using systems::attach_skeleton;
using systems::attach_walker;
using systems::gait_size;
using systems::GaitSize;
using systems::make_gait;
using systems::spawn_person;

namespace {

// ANSUR II stature and BMI, mean and SD (docs/anthropometry.md §3).
struct SexFigures {
  double stature_mean, stature_sd, bmi_mean, bmi_sd;
  double speed_mean;  // free walking speed, m/s (docs/crowds.md, "People")
};
constexpr SexFigures kMen{1.756, 0.069, 27.7, 4.0, 1.41};
constexpr SexFigures kWomen{1.628, 0.064, 25.5, 3.5, 1.27};
// Within one sex: the population's 0.26 m/s less the part the sexes' means explain
// (sqrt(0.26² − 0.07²) ≈ 0.25; docs/crowds.md).
constexpr double kSpeedSdWithinSex = 0.25;
constexpr double kSpeedMin = 0.5, kSpeedMax = 2.0;  // m/s: truncation of the normal

// The standard normal quantile, by bisection on the CDF (64 halvings: exact to double).
double normal_quantile(double p) {
  double lo = -8, hi = 8;
  for (int i = 0; i < 64; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {  // splitmix64 of a combination
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Distance from q to the nearest edge of polygon p.
float edge_distance(std::span<const glm::vec2> p, glm::vec2 q) {
  float d = std::numeric_limits<float>::max();
  for (std::size_t i = 0, n = p.size(); i < n; ++i) d = std::min(d, distance_to_segment(p[i], p[(i + 1) % n], q));
  return d;
}

struct FreeFloor {
  const FloorPlan& plan;
  std::vector<PlanPolygon> solids;
  float clearance;  // m: a centre keeps this far from every wall and the floor's edge
  bool free(glm::vec2 q) const {
    bool on_floor = false;
    for (const PlanPolygon& f : plan.floor)
      if (contains(f, q) && edge_distance(f, q) >= clearance) on_floor = true;
    if (!on_floor) return false;
    for (const PlanPolygon& s : solids)
      if (contains(s, q) || edge_distance(s, q) < clearance) return false;
    return true;
  }
};

// Lattice points of spacing s (hexagonal) inside region r that are free floor and
// clear of the people already placed.
std::vector<glm::vec2> lattice(const PlanPolygon& r, float s, glm::vec2 offset, const FreeFloor& floor,
                               const std::vector<glm::vec2>& placed, float min_gap) {
  const auto [lo, hi] = bounds(r);
  const float row = s * 0.8660254f;  // √3/2
  std::vector<glm::vec2> out;
  int j = 0;
  for (float z = lo.y + offset.y * row; z <= hi.y; z += row, ++j) {
    for (float x = lo.x + offset.x * s + (j % 2 ? 0.5f * s : 0.0f); x <= hi.x; x += s) {
      const glm::vec2 q(x, z);
      if (!contains(r, q) || !floor.free(q)) continue;
      bool clear = true;
      for (glm::vec2 p : placed)
        if (glm::distance(p, q) < min_gap) {
          clear = false;
          break;
        }
      if (clear) out.push_back(q);
    }
  }
  return out;
}

}  // namespace

BodyTemplate template_from_file(const std::filesystem::path& file, bool female) {
  const std::vector<Posture> keys = io::keyframe_postures();
  auto key = [&](std::string_view name) -> const Posture& {
    for (const Posture& p : keys)
      if (p.name == name) return p;
    throw CrowdError("crowd: the generator has no '" + std::string(name) + "' posture");
  };
  BodyTemplate t;
  try {
    BodyModel model = io::load_model_with_joints(file);
    t.gait = make_gait(model, key("rest"), key("walk1"), key("walk2"), key("side1"), key("side2"));
    t.stature = model_stature(model);
    // The radius as the generated bodies': the mean of half the shoulders' breadth
    // and half the chest's depth, here measured on the rest mesh.
    float breadth = 0, depth = 0;
    for (const char* seg : {"Chest", "Left_Shoulder", "Right_Shoulder"}) {
      const int mi = model.find_mesh(seg);
      if (mi < 0) continue;
      for (const glm::vec3& v : model.meshes[static_cast<std::size_t>(mi)].positions)
        breadth = std::max(breadth, 2 * std::abs(v.x));
    }
    const int chest = model.find_mesh("Chest");
    if (chest >= 0) {
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      for (const glm::vec3& v : model.meshes[static_cast<std::size_t>(chest)].positions) {
        lo = std::min(lo, v.z);
        hi = std::max(hi, v.z);
      }
      if (hi > lo) depth = hi - lo;
    }
    if (breadth > 0 && depth > 0) t.radius = 0.25f * (breadth + depth);
    t.body = make_body_asset(std::move(model));
  } catch (const CrowdError&) {
    throw;
  } catch (const std::exception& e) {
    throw CrowdError("crowd: body '" + file.generic_string() + "': " + e.what());
  }
  t.female = female;
  return t;
}

std::vector<BodyTemplate> make_templates(const TemplateOptions& o) {
  if (o.templates < 0 || o.templates > 64)
    throw CrowdError("crowd: expected 0 .. 64 body templates, got " + std::to_string(o.templates));
  if (o.templates == 0) return {};
  const int women = o.templates / 2, men = o.templates - women;
  const std::vector<Posture> keys = io::keyframe_postures();
  auto key = [&](std::string_view name) -> const Posture& {
    for (const Posture& p : keys)
      if (p.name == name) return p;
    throw CrowdError("crowd: the generator has no '" + std::string(name) + "' posture");
  };
  ecs::Rng rng(mix(o.seed, 0xB0D1E5));
  std::vector<BodyTemplate> out;
  for (int i = 0; i < o.templates; ++i) {
    const bool female = i >= men;
    const int k = female ? i - men : i, n = female ? women : men;
    const SexFigures& f = female ? kWomen : kMen;
    io::BodyParams p;
    p.sex = female ? io::Sex::female : io::Sex::male;
    // Statures on the quantiles of the sex's distribution, clamped to the generator's range.
    p.stature = std::clamp(f.stature_mean + f.stature_sd * normal_quantile((k + 0.5) / n), 1.45, 2.15);
    p.bmi = std::clamp(rng.normal(f.bmi_mean, f.bmi_sd), 18.5, 36.0);
    p.seed = mix(o.seed, static_cast<std::uint64_t>(i));
    p.lod = o.reduced ? io::BodyLod::reduced : io::BodyLod::full;
    p.hands = o.fingers ? io::Hands::fingers : io::Hands::mittens;
    p.name = std::string(female ? "woman" : "man") + std::to_string(k);
    const io::BodyDimensions dims = io::body_dimensions(p);
    BodyModel model = io::generate_body(p);
    BodyTemplate t;
    t.gait = make_gait(model, key("rest"), key("walk1"), key("walk2"), key("side1"), key("side2"));
    t.body = make_body_asset(std::move(model));
    if (!o.reduced && o.mesh_lods) {
      io::BodyParams q = p;
      q.lod = io::BodyLod::reduced;
      t.body = with_mesh_lods(*t.body, {make_body_asset(io::generate_body(q))});
    }
    t.female = female;
    t.stature = static_cast<float>(p.stature);
    t.radius = static_cast<float>(0.25 * (dims.bideltoid_breadth + dims.chest_depth));
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<Placement> place_people(const FloorPlan& plan, std::span<const BodyTemplate> templates, std::uint64_t seed,
                                    float radius) {
  if (templates.empty()) throw CrowdError("crowd: no body templates to place people with");
  std::vector<std::uint16_t> men, women;
  float r_max = 0;
  for (std::size_t i = 0; i < templates.size(); ++i) {
    (templates[i].female ? women : men).push_back(static_cast<std::uint16_t>(i));
    r_max = std::max(r_max, templates[i].radius);
  }
  r_max = std::max(r_max, radius);
  const FreeFloor floor{plan, solid_polygons(plan), r_max + 0.01f};
  const float min_gap = 2 * r_max + 0.01f;
  std::vector<Placement> out;
  std::vector<glm::vec2> placed;
  for (std::size_t ri = 0; ri < plan.regions.size(); ++ri) {
    const PlanRegion& reg = plan.regions[ri];
    const float a = area(reg.polygon);
    const auto n = static_cast<std::size_t>(std::max(0, region_people(reg)));
    if (n == 0) continue;
    ecs::Rng rng(mix(seed, 0x5EED0000ull + ri));
    // The hexagonal lattice that holds n points in the area, shrunk until enough of
    // its points are free (walls and earlier regions take some), down to bodies
    // just not touching.
    float s = std::sqrt(2.0f * a / (std::sqrt(3.0f) * static_cast<float>(n)));
    std::vector<glm::vec2> pts;
    for (;;) {
      const glm::vec2 offset(static_cast<float>(rng.uniform()), static_cast<float>(rng.uniform()));
      pts = lattice(reg.polygon, std::max(s, min_gap), offset, floor, placed, min_gap);
      if (pts.size() >= n || s <= min_gap) break;
      s *= 0.95f;
    }
    if (pts.size() < n) {
      // A region too narrow for the lattice (a thin wedge): points drawn at random
      // over it, each kept when it is free and clear of those kept before.
      const auto [lo, hi] = bounds(reg.polygon);
      std::vector<glm::vec2> drawn;
      std::vector<glm::vec2> taken = placed;
      for (std::size_t tries = 0; tries < 400 * n && drawn.size() < n; ++tries) {
        const glm::vec2 q(static_cast<float>(rng.uniform(lo.x, hi.x)), static_cast<float>(rng.uniform(lo.y, hi.y)));
        if (!contains(reg.polygon, q) || !floor.free(q)) continue;
        bool clear = true;
        for (glm::vec2 t : taken) clear = clear && glm::distance(t, q) >= min_gap;
        if (!clear) continue;
        drawn.push_back(q);
        taken.push_back(q);
      }
      if (drawn.size() > pts.size()) {
        pts = std::move(drawn);
        s = min_gap;  // no slack left to jitter in
      }
    }
    if (pts.size() < n)
      throw CrowdError("crowd: region '" + reg.name + "': only " + std::to_string(pts.size()) + " of its " +
                       std::to_string(n) + " people fit on its free floor (" + std::to_string(a) + " m², bodies " +
                       std::to_string(2 * r_max) + " m wide)");
    // n of the points, chosen at random but kept in lattice order.
    std::vector<std::size_t> idx(pts.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    for (std::size_t i = 0; i < n; ++i)
      std::swap(idx[i], idx[i + rng.below(static_cast<std::uint32_t>(idx.size() - i))]);
    idx.resize(n);
    std::sort(idx.begin(), idx.end());
    const float spacing = std::max(s, min_gap);
    for (std::size_t i : idx) {
      Placement pl;
      pl.position = pts[i];
      // Jitter within the lattice's slack, when the jittered point is still free.
      const float slack = 0.5f * (spacing - min_gap);
      if (slack > 0.005f) {
        const float ang = static_cast<float>(rng.uniform(0, 6.283185307179586)),
                    rad = slack * static_cast<float>(rng.uniform());
        const glm::vec2 q = pts[i] + rad * glm::vec2(std::cos(ang), std::sin(ang));
        if (contains(reg.polygon, q) && floor.free(q)) pl.position = q;
      }
      pl.region = static_cast<std::uint16_t>(ri);
      const bool female = !women.empty() && (men.empty() || rng.uniform() < reg.female_share);
      const auto& pool = female ? women : men;
      pl.body = pool[rng.below(static_cast<std::uint32_t>(pool.size()))];
      if (reg.speed) {
        pl.free_speed = *reg.speed;
      } else {
        const double mean = female ? kWomen.speed_mean : kMen.speed_mean;
        double v;
        do v = rng.normal(mean, kSpeedSdWithinSex);
        while (v < kSpeedMin || v > kSpeedMax);
        pl.free_speed = static_cast<float>(v);
      }
      pl.start_time = reg.premovement_max > reg.premovement_min ? rng.uniform(reg.premovement_min, reg.premovement_max)
                                                                : static_cast<double>(reg.premovement_min);
      placed.push_back(pl.position);
      out.push_back(pl);
    }
  }
  return out;
}

namespace {
// Straight towards the region's goal (its first waypoint, or the nearest open exit):
// the navigation turns people properly once it has their paths.
float initial_heading(const FloorPlan& plan, const PlanRegion& reg, std::uint16_t goal, glm::vec2 at) {
  if (reg.heading) return *reg.heading;
  glm::vec2 to = at;
  if (goal != CrowdMember::kNoGoal && !plan.goals[goal].waypoints.empty()) {
    to = plan.goals[goal].waypoints.front();
  } else {
    float best = std::numeric_limits<float>::max();
    for (const PlanExit& e : plan.exits)
      if (e.open && glm::distance(at, 0.5f * (e.a + e.b)) < best) {
        best = glm::distance(at, 0.5f * (e.a + e.b));
        to = 0.5f * (e.a + e.b);
      }
  }
  const glm::vec2 d = to - at;
  return glm::dot(d, d) > 1e-8f ? std::atan2(d.x, d.y) : 0.0f;
}
}  // namespace

std::vector<ecs::Entity> spawn_people(ecs::World& w, const FloorPlan& plan, std::span<const BodyTemplate> templates,
                                      std::span<const Placement> people, const SpawnOptions& options) {
  std::vector<ecs::Entity> out;
  const std::size_t count = options.only.empty() ? people.size() : options.only.size();
  out.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = options.only.empty() ? k : options.only[k];
    if (i >= people.size())
      throw CrowdError("crowd: person " + std::to_string(i) + " asked for, of " + std::to_string(people.size()));
    const Placement& pl = people[i];
    if (pl.body >= templates.size() || pl.region >= plan.regions.size())
      throw CrowdError("crowd: person " + std::to_string(i) + " names body " + std::to_string(pl.body) + " or region " +
                       std::to_string(pl.region) + ", which do not exist");
    const PlanRegion& reg = plan.regions[pl.region];
    std::uint16_t goal = CrowdMember::kNoGoal;
    if (!reg.goal.empty()) {
      const int g = find_named(plan.goals, reg.goal);
      if (g < 0)
        throw CrowdError("crowd: region '" + reg.name + "' names goal '" + reg.goal + "', which the plan lacks");
      goal = static_cast<std::uint16_t>(g);
    }
    const BodyTemplate& t = templates[pl.body];
    RootTransform root;
    root.translation = glm::vec3(pl.position.x, 0.0f, pl.position.y);
    root.heading = initial_heading(plan, reg, goal, pl.position);
    const ecs::Entity e = spawn_person(w, t.body, root);
    CrowdMember m;
    m.id = static_cast<std::uint32_t>(i);
    m.region = pl.region;
    m.goal = goal;
    m.radius = t.radius;
    m.free_speed = pl.free_speed;
    m.start_time = pl.start_time;
    m.start = pl.position;
    w.set(e, m);
    w.set(e, CrowdMotion{pl.position, glm::vec2(0.0f)});
    w.set(e, PreferredVelocity{});
    w.set(e, RequestedVelocity{});
    w.set(e, NavPath{});
    if (options.walkers) {
      attach_walker(w, e, t.gait, t.stature);
      const GaitSize g = gait_size(t.stature);
      w.set(e, VelocityWalker{.step0 = g.step_length, .cadence0 = g.cadence});
    } else {
      attach_skeleton(w, e);
      w.set(e, PointMover{});
    }
    out.push_back(e);
  }
  return out;
}

}  // namespace simhuman::crowd
