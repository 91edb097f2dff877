// A crowd person's whole state as bytes (see person_state.hpp). Every field goes
// out one by one, never a struct's raw bytes: structs with padding would carry
// stray bytes into the record and its hash.
#include "systems/crowd/person_state.hpp"

#include <cmath>
#include <limits>

#include "components/crowd.hpp"
#include "components/joint.hpp"
#include "components/person.hpp"
#include "components/walk.hpp"
#include "ecs/hash.hpp"
#include "systems/crowd/realise.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"
#include "systems/walk.hpp"

namespace simhuman::crowd {

namespace {

constexpr std::uint8_t kWalker = 1, kPoint = 2;
constexpr std::size_t kMaxCorners = 1u << 16;

template <typename E>
void put_enum(ByteWriter& o, E v) {
  o.put(static_cast<std::uint8_t>(v));
}
template <typename E>
E get_enum(ByteReader& in, const char* what, E last) {
  const auto v = in.get<std::uint8_t>(what);
  if (v > static_cast<std::uint8_t>(last))
    in.fail(std::string(what) + ": " + std::to_string(v) + ", expected 0.." +
            std::to_string(static_cast<unsigned>(last)));
  return static_cast<E>(v);
}
bool get_bool(ByteReader& in, const char* what) {
  const auto v = in.get<std::uint8_t>(what);
  if (v > 1) in.fail(std::string(what) + ": " + std::to_string(v) + ", expected 0 or 1");
  return v != 0;
}

void put_member(ByteWriter& o, const CrowdMember& m) {
  o.put(m.id);
  o.put(m.region);
  o.put(m.goal);
  o.put(m.waypoint);
  put_enum(o, m.phase);
  o.put(m.radius);
  o.put(m.free_speed);
  o.put(m.start_time);
  o.put(m.end_time);
  o.put(m.start);
}
CrowdMember get_member(ByteReader& in) {
  CrowdMember m;
  m.id = in.get<std::uint32_t>("CrowdMember.id");
  m.region = in.get<std::uint16_t>("CrowdMember.region");
  m.goal = in.get<std::uint16_t>("CrowdMember.goal");
  m.waypoint = in.get<std::uint16_t>("CrowdMember.waypoint");
  m.phase = get_enum(in, "CrowdMember.phase", CrowdPhase::left);
  m.radius = in.get_finite<float>("CrowdMember.radius");
  m.free_speed = in.get_finite<float>("CrowdMember.free_speed");
  m.start_time = in.get_finite<double>("CrowdMember.start_time");
  m.end_time = in.get_finite<double>("CrowdMember.end_time");
  m.start = in.get_finite<glm::vec2>("CrowdMember.start");
  if (!(m.radius > 0 && m.radius < 2) || !std::isfinite(m.free_speed))
    in.fail("CrowdMember of person " + std::to_string(m.id) + ": radius " + std::to_string(m.radius) +
            " m, expected 0..2 m, and a finite speed");
  return m;
}

void put_requested(ByteWriter& o, const RequestedVelocity& r) {
  o.put(r.value);
  o.put(static_cast<std::uint8_t>(r.brake));
  o.put(r.room);
  o.put(r.ahead);
  for (const glm::vec3& n : r.nearby) o.put(n);
  o.put(r.nearby_count);
  o.put(r.preferred);
}
RequestedVelocity get_requested(ByteReader& in) {
  RequestedVelocity r;
  r.value = in.get_finite<glm::vec2>("RequestedVelocity.value");
  r.brake = get_bool(in, "RequestedVelocity.brake");
  r.room = in.get<float>("RequestedVelocity.room");
  r.ahead = in.get<float>("RequestedVelocity.ahead");
  if (std::isnan(r.room) || std::isnan(r.ahead) || r.room < 0 || r.ahead < 0)
    in.fail("RequestedVelocity.room/ahead: expected distances (m, or infinity), got NaN or a negative");
  for (glm::vec3& n : r.nearby) n = in.get_finite<glm::vec3>("RequestedVelocity.nearby");
  r.nearby_count = in.get<std::uint8_t>("RequestedVelocity.nearby_count");
  if (r.nearby_count > RequestedVelocity::kNearby)
    in.fail("RequestedVelocity.nearby_count " + std::to_string(r.nearby_count) + ", expected at most " +
            std::to_string(RequestedVelocity::kNearby));
  r.preferred = in.get_finite<glm::vec2>("RequestedVelocity.preferred");
  return r;
}

void put_path(ByteWriter& o, const NavPath& p) {
  o.put_vector(p.corners);
  o.put(p.next);
  o.put(p.mesh_version);
  o.put(p.target);
  o.put(static_cast<std::uint8_t>(p.valid));
  o.put(static_cast<std::uint8_t>(p.reaches));
  o.put(p.replan_in);
}
NavPath get_path(ByteReader& in) {
  NavPath p;
  p.corners = in.get_finite_vector<glm::vec2>("NavPath.corners", kMaxCorners);
  p.next = in.get<std::uint32_t>("NavPath.next");
  p.mesh_version = in.get<std::uint32_t>("NavPath.mesh_version");
  p.target = in.get_finite<glm::vec2>("NavPath.target");
  p.valid = get_bool(in, "NavPath.valid");
  p.reaches = get_bool(in, "NavPath.reaches");
  p.replan_in = in.get_finite<float>("NavPath.replan_in");
  // `next` may run past the corners: a failed re-plan clears them and leaves it
  // (navigation clamps it); only a number no path could reach is refused.
  if (p.next > kMaxCorners)
    in.fail("NavPath.next " + std::to_string(p.next) + ", expected at most " + std::to_string(kMaxCorners));
  return p;
}

void put_step(ByteWriter& o, const WalkStep& s) {
  put_enum(o, s.kind);
  o.put(s.duration);
  o.put_vector(s.from);
  put_enum(o, s.mid);
  put_enum(o, s.to);
  put_enum(o, s.stance);
  for (const float f : {s.swing_slope0, s.swing_slope1, s.twist_slope0, s.twist_slope1, s.lift, s.heading0, s.pivot})
    o.put(f);
  o.put(s.twist0);
}
WalkStep get_step(ByteReader& in, std::size_t joints) {
  WalkStep s;
  s.kind = get_enum(in, "WalkStep.kind", WalkStep::Kind::pivot);
  s.duration = in.get_finite<float>("WalkStep.duration");
  s.from = in.get_finite_vector<glm::vec3>("WalkStep.from", joints);
  s.mid = get_enum(in, "WalkStep.mid", WalkStep::Key::side2_right);
  s.to = get_enum(in, "WalkStep.to", WalkStep::Key::side2_right);
  s.stance = get_enum(in, "WalkStep.stance", Easing::ease_out);
  for (float* f : {&s.swing_slope0, &s.swing_slope1, &s.twist_slope0, &s.twist_slope1, &s.lift, &s.heading0, &s.pivot})
    *f = in.get_finite<float>("WalkStep");
  s.twist0 = in.get_finite<glm::vec2>("WalkStep.twist0");
  return s;
}

void put_walker(ByteWriter& o, const Walker& wk) {
  put_enum(o, wk.command);
  o.put(wk.turn_request);
  o.put(static_cast<std::uint8_t>(wk.drive_arms));
  o.put(static_cast<std::uint8_t>(wk.halt));
  o.put(wk.step_length);
  o.put(wk.cadence);
  o.put(wk.backward_step);
  put_enum(o, wk.state);
  o.put(wk.phase);
  put_enum(o, wk.planted);
  o.put(wk.steps);
  o.put(wk.steps_announced);
  o.put(wk.turns);
  o.put(wk.clamped);
  o.put(wk.keys ? wk.keys->step_length : std::numeric_limits<float>::quiet_NaN());
  put_step(o, wk.step);
  o.put(static_cast<std::int8_t>(wk.direction));
  o.put(wk.twist);
  o.put_vector(wk.base);
  for (int leg = 0; leg < 2; ++leg) {
    o.put(wk.feet.matrix[leg]);
    for (const glm::vec3& a : wk.feet.angles[leg]) o.put(a);
    o.put(wk.feet.valid[leg]);
  }
}
void get_walker(ByteReader& in, Walker& wk, std::size_t joints) {
  wk.command = get_enum(in, "Walker.command", WalkCommand::side_right);
  wk.turn_request = in.get_finite<float>("Walker.turn_request");
  wk.drive_arms = get_bool(in, "Walker.drive_arms");
  wk.halt = get_bool(in, "Walker.halt");
  wk.step_length = in.get_finite<float>("Walker.step_length");
  wk.cadence = in.get_finite<float>("Walker.cadence");
  wk.backward_step = in.get_finite<float>("Walker.backward_step");
  wk.state = get_enum(in, "Walker.state", WalkState::side_right);
  wk.phase = in.get_finite<float>("Walker.phase");
  wk.planted = get_enum(in, "Walker.planted", Foot::right);
  wk.steps = in.get<std::uint32_t>("Walker.steps");
  wk.steps_announced = in.get<std::uint32_t>("Walker.steps_announced");
  wk.turns = in.get<std::uint32_t>("Walker.turns");
  wk.clamped = in.get<std::uint32_t>("Walker.clamped");
  const auto keys = in.get<float>("Walker.keys");
  if (!std::isnan(keys)) {
    if (!(keys > 0 && keys < 3)) in.fail("Walker.keys: step length " + std::to_string(keys) + " m, expected 0..3 m");
    try {
      wk.keys = systems::cached_gait_keys(*wk.gait, keys);
    } catch (const std::invalid_argument& e) {
      in.fail(std::string("Walker.keys: ") + e.what());
    }
  }
  wk.step = get_step(in, joints);
  const auto dir = in.get<std::int8_t>("Walker.direction");
  if (dir != 1 && dir != -1) in.fail("Walker.direction " + std::to_string(dir) + ", expected 1 or -1");
  wk.direction = dir > 0 ? 1 : -1;
  wk.twist = in.get_finite<glm::vec2>("Walker.twist");
  wk.base = in.get_finite_vector<glm::vec3>("Walker.base", joints);
  if (wk.base.size() != joints)
    in.fail("Walker.base: " + std::to_string(wk.base.size()) + " joints, expected " + std::to_string(joints));
  for (int leg = 0; leg < 2; ++leg) {
    wk.feet.matrix[leg] = in.get_finite<glm::mat4>("Walker.feet.matrix");
    for (glm::vec3& a : wk.feet.angles[leg]) a = in.get_finite<glm::vec3>("Walker.feet.angles");
    wk.feet.valid[leg] = in.get<std::uint8_t>("Walker.feet.valid");
  }
}

void put_skate(ByteWriter& o, const FootSkate& f) {
  o.put(f.threshold);
  o.put(f.current);
  o.put(f.max);
  o.put(f.steps);
  o.put(f.seen_steps);
  put_enum(o, f.foot);
  for (const float t : f.travel) o.put(t);
  for (const auto& leg : f.last)
    for (const glm::vec3& p : leg) o.put(p);
  for (const bool b : f.have_last) o.put(static_cast<std::uint8_t>(b));
}
FootSkate get_skate(ByteReader& in) {
  FootSkate f;
  f.threshold = in.get_finite<float>("FootSkate.threshold");
  f.current = in.get_finite<float>("FootSkate.current");
  f.max = in.get_finite<float>("FootSkate.max");
  f.steps = in.get<std::uint32_t>("FootSkate.steps");
  f.seen_steps = in.get<std::uint32_t>("FootSkate.seen_steps");
  f.foot = get_enum(in, "FootSkate.foot", Foot::right);
  for (float& t : f.travel) t = in.get_finite<float>("FootSkate.travel");
  for (auto& leg : f.last)
    for (glm::vec3& p : leg) p = in.get_finite<glm::vec3>("FootSkate.last");
  for (bool& b : f.have_last) b = get_bool(in, "FootSkate.have_last");
  return f;
}

void put_velocity_walker(ByteWriter& o, const VelocityWalker& v) {
  for (const float f : {v.step0, v.cadence0, v.stop_speed, v.start_speed, v.turn_on_spot, v.stop_to_turn,
                        v.heading_tolerance, v.patience, v.held_speed, v.held})
    o.put(f);
}
VelocityWalker get_velocity_walker(ByteReader& in) {
  VelocityWalker v;
  for (float* f : {&v.step0, &v.cadence0, &v.stop_speed, &v.start_speed, &v.turn_on_spot, &v.stop_to_turn,
                   &v.heading_tolerance, &v.patience, &v.held_speed, &v.held})
    *f = in.get_finite<float>("VelocityWalker");
  return v;
}

}  // namespace

void write_person(const ecs::World& w, ecs::Entity e, std::uint16_t body, ByteWriter& o) {
  const Person* p = w.alive(e) ? w.try_get<Person>(e) : nullptr;
  const CrowdMember* m = p ? w.try_get<CrowdMember>(e) : nullptr;
  const Walker* wk = m ? w.try_get<Walker>(e) : nullptr;
  const PointMover* pm = m ? w.try_get<PointMover>(e) : nullptr;
  if (!m || (!wk && !pm))
    throw PersonStateError("write_person: expected a crowd person (spawn_people), got " + w.describe(e));
  o.put(body);
  o.put(wk ? kWalker : kPoint);
  put_member(o, *m);
  const CrowdMotion& mo = w.get<CrowdMotion>(e);
  o.put(mo.position);
  o.put(mo.velocity);
  o.put(mo.previous);
  o.put(w.get<PreferredVelocity>(e).value);
  put_requested(o, w.get<RequestedVelocity>(e));
  put_path(o, w.get<NavPath>(e));
  const RootTransform& root = w.get<RootTransform>(e);
  o.put(root.translation);
  o.put(root.heading);
  o.put(static_cast<std::int32_t>(p->joint_lod));
  o.put(static_cast<std::uint32_t>(p->joints.size()));
  for (const ecs::Entity j : p->joints) {
    const Joint& jt = w.get<Joint>(j);
    o.put(jt.angles);
    o.put(static_cast<std::uint8_t>(jt.fixed));
  }
  if (wk) {
    put_walker(o, *wk);
    put_skate(o, w.get<FootSkate>(e));
    put_velocity_walker(o, w.get<VelocityWalker>(e));
  } else {
    o.put(pm->max_acceleration);
    o.put(pm->velocity);
  }
}

ecs::Entity read_person(ecs::World& w, ByteReader& in, std::span<const BodyTemplate> templates) {
  const auto body = in.get<std::uint16_t>("body template");
  if (body >= templates.size())
    in.fail("body template " + std::to_string(body) + ", expected one of the " + std::to_string(templates.size()));
  const auto kind = in.get<std::uint8_t>("locomotion");
  if (kind != kWalker && kind != kPoint)
    in.fail("locomotion " + std::to_string(kind) + ", expected 1 (walker) or 2 (point)");
  const CrowdMember m = get_member(in);
  CrowdMotion mo;
  mo.position = in.get_finite<glm::vec2>("CrowdMotion.position");
  mo.velocity = in.get_finite<glm::vec2>("CrowdMotion.velocity");
  mo.previous = in.get_finite<glm::vec2>("CrowdMotion.previous");
  const PreferredVelocity pv{in.get_finite<glm::vec2>("PreferredVelocity")};
  const RequestedVelocity rv = get_requested(in);
  NavPath path = get_path(in);
  RootTransform root;
  root.translation = in.get_finite<glm::vec3>("RootTransform.translation");
  root.heading = in.get_finite<float>("RootTransform.heading");
  const auto lod = in.get<std::int32_t>("Person.joint_lod");
  const BodyTemplate& t = templates[body];
  const std::size_t joints = t.body->model.joints.size();
  const auto count = in.get<std::uint32_t>("joint count");
  if (count != joints)
    in.fail("person " + std::to_string(m.id) + " has " + std::to_string(count) + " joints, its body template " +
            std::to_string(body) + " " + std::to_string(joints));
  std::vector<glm::vec3> angles(joints);
  std::vector<std::uint8_t> fixed(joints);
  for (std::size_t j = 0; j < joints; ++j) {
    angles[j] = in.get_finite<glm::vec3>("joint angles");
    fixed[j] = get_bool(in, "joint fixed") ? 1 : 0;
  }
  // Everything read and checked up to the walker; the person is made only now, so
  // a bad record above leaves the world as it was.
  Walker wk;
  FootSkate skate;
  VelocityWalker vw;
  PointMover pm;
  if (kind == kWalker) {
    wk.gait = t.gait;
    get_walker(in, wk, joints);
    skate = get_skate(in);
    vw = get_velocity_walker(in);
  } else {
    pm.max_acceleration = in.get_finite<float>("PointMover.max_acceleration");
    pm.velocity = in.get_finite<glm::vec2>("PointMover.velocity");
  }
  const ecs::Entity e = systems::spawn_person(w, t.body, root);
  Person& p = w.get<Person>(e);
  p.joint_lod = lod;
  for (std::size_t j = 0; j < joints; ++j) {
    Joint& jt = w.get<Joint>(p.joints[j]);
    jt.angles = angles[j];
    jt.fixed = fixed[j] != 0;
  }
  w.set(e, m);
  w.set(e, mo);
  w.set(e, pv);
  w.set(e, rv);
  w.set(e, std::move(path));
  if (kind == kWalker) {
    systems::attach_walker(w, e, t.gait, t.stature);
    wk.scratch.resize(joints);
    w.set<Walker>(e, std::move(wk));
    w.set(e, skate);
    w.set(e, vw);
  } else {
    systems::attach_skeleton(w, e);
    w.set(e, pm);
  }
  systems::update_skeleton(w, e);
  return e;
}

std::uint64_t person_state_hash(const ecs::World& w, ecs::Entity e, std::uint16_t body) {
  ByteWriter o;
  write_person(w, e, body, o);
  ecs::Hasher h;
  h.bytes(o.bytes().data(), o.bytes().size());
  return h.value();
}

}  // namespace simhuman::crowd
