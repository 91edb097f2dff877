// The embedding facade (see simulation.hpp).
#include "app/simulation.hpp"

#include <cmath>
#include <stdexcept>

#include <glm/geometric.hpp>

#include "components/person.hpp"
#include "components/reach.hpp"
#include "components/transform.hpp"
#include "ecs/error.hpp"
#include "io/model_file.hpp"
#include "io/posture_file.hpp"
#include "systems/actions.hpp"
#include "systems/agent.hpp"
#include "systems/physics.hpp"
#include "systems/reach.hpp"
#include "systems/skeleton.hpp"
#include "systems/spawn.hpp"
#include "systems/walk.hpp"

namespace simhuman {

namespace {
ecs::Scheduler::Options scheduler_options(const SimulationOptions& o) {
  if (!(o.fixed_dt > 0 && o.fixed_dt <= 0.1)) throw std::invalid_argument("Simulation: fixed_dt must be in (0, 0.1] s");
  return {.threads = o.threads, .fixed_dt = o.fixed_dt, .max_fixed_steps = 1000000};
}

Posture read_posture_for(const std::filesystem::path& dir, const char* name, const BodyModel& body) {
  return io::read_posture(dir / (std::string(name) + ".pos"), &body);
}
}  // namespace

Simulation::Simulation(SimulationOptions options)
    : owned_(std::make_unique<ecs::World>()), world_(owned_.get()), options_(std::move(options)),
      scheduler_(scheduler_options(options_)) {
  if (options_.room) systems::add_room(*world_, options_.room_half_x, options_.room_half_z);
}

Simulation::Simulation(ecs::World& world, SimulationOptions options)
    : world_(&world), options_(std::move(options)), scheduler_(scheduler_options(options_)) {}

Simulation::~Simulation() = default;

void Simulation::build() {
  if (built_) return;
  systems::add_behaviour(scheduler_, *world_);
  scheduler_.build();
  built_ = true;
}

ecs::Entity Simulation::add_human(const std::filesystem::path& model, glm::vec3 position, float heading) {
  std::error_code ec;
  const std::filesystem::path key = std::filesystem::weakly_canonical(model, ec);
  auto it = bodies_.find(ec ? model : key);
  if (it == bodies_.end())
    it = bodies_.emplace(ec ? model : key, make_body_asset(io::load_model(model))).first;
  const ecs::Entity p = systems::spawn_person(*world_, it->second, RootTransform{position, heading});
  make_actor(p, options_.data_dir.empty() ? model.parent_path() : options_.data_dir);
  return p;
}

void Simulation::make_actor(ecs::Entity person, const std::filesystem::path& data_dir) {
  ecs::World& w = *world_;
  if (!w.alive(person) || !w.has<Person>(person)) throw ecs::Error("make_actor: " + w.describe(person) + " is not a person");
  const std::shared_ptr<const BodyAsset>& body = w.get<Person>(person).body;
  const std::filesystem::path dir = data_dir.empty() ? options_.data_dir : data_dir;
  const BodyModel& m = body->model;
  auto g = gaits_.find(body.get());
  if (g == gaits_.end()) {
    g = gaits_.emplace(body.get(), systems::make_gait(m, read_posture_for(dir, "rest", m), read_posture_for(dir, "walk1", m),
                                                      read_posture_for(dir, "walk2", m), read_posture_for(dir, "side1", m),
                                                      read_posture_for(dir, "side2", m)))
            .first;
    systems::ActionPostures ap{read_posture_for(dir, "rest", m), read_posture_for(dir, "throw", m),
                               read_posture_for(dir, "kick", m)};
    action_sets_[body.get()] = systems::make_action_set(*body, ap);
  }
  systems::attach_skeleton(w, person);
  if (!w.has<Walker>(person)) systems::attach_walker(w, person, g->second, action_sets_[body.get()]->stature);
}

ecs::Entity Simulation::add_ball(glm::dvec3 position, glm::dvec3 velocity, const RigidBall& ball) {
  return systems::spawn_ball(*world_, ball, position, velocity);
}

const ActionSet& Simulation::actions(ecs::Entity human) const {
  const Person* p = world_->try_get<Person>(human);
  if (!p) throw ecs::Error(world_->describe(human) + " is not a person");
  auto it = action_sets_.find(p->body.get());
  if (it == action_sets_.end()) throw ecs::Error(world_->describe(human) + " is not an actor (make_actor)");
  return *it->second;
}

void Simulation::play_catch(ecs::Entity a, ecs::Entity b, ecs::Entity ball) {
  for (ecs::Entity h : {a, b}) actions(h);
  systems::attach_agent(*world_, a, ball, b, action_sets_.at(world_->get<Person>(a).body.get()));
  systems::attach_agent(*world_, b, ball, a, action_sets_.at(world_->get<Person>(b).body.get()));
}

void Simulation::walk(ecs::Entity h) { systems::walk(*world_, h, WalkCommand::forward); }
void Simulation::walk_backward(ecs::Entity h) { systems::walk(*world_, h, WalkCommand::backward); }
void Simulation::step_sideways(ecs::Entity h, Side side) {
  systems::walk(*world_, h, side == Side::left ? WalkCommand::side_left : WalkCommand::side_right);
}
void Simulation::stop(ecs::Entity h) { systems::walk(*world_, h, WalkCommand::stop); }
void Simulation::turn(ecs::Entity h, float radians) { systems::turn_by(*world_, h, radians); }

void Simulation::reach(ecs::Entity h, glm::vec3 target, Side side, bool bend) {
  const ActionSet& a = actions(h);
  const int s = static_cast<int>(side);
  systems::start_reach(*world_, h, target, bend ? a.reach_low[s] : a.reach[s]);
  if (Walker* wk = world_->try_get<Walker>(h)) wk->drive_arms = false;
}

void Simulation::stop_reaching(ecs::Entity h) {
  systems::stop_reach(*world_, h);
  if (Walker* wk = world_->try_get<Walker>(h)) wk->drive_arms = true;
}

void Simulation::look_at(ecs::Entity h, glm::vec3 point) {
  actions(h);
  if (!std::isfinite(point.x + point.y + point.z)) throw std::invalid_argument("look_at: the point must be finite");
  world_->set<LookAt>(h, LookAt{point});
}

bool Simulation::grasp(ecs::Entity h, ecs::Entity ball, Side side) {
  const ActionSet& a = actions(h);
  if (!world_->has<BallState>(ball)) throw ecs::Error(world_->describe(ball) + " is not a ball");
  const glm::vec3 palm = hand_position(h, side);
  if (glm::length(glm::vec3(world_->get<BallState>(ball).position) - palm) > 0.25f) return false;
  const int s = static_cast<int>(side);
  systems::grasp_ball(*world_, ball, world_->get<Person>(h).joints[a.hand[s]], a.palm[s],
                      world_->get<RigidBall>(ball).radius);
  if (BallPlay* play = world_->try_get<BallPlay>(ball)) {
    play->holder = h;
    play->in_flight = false;
    play->chaser = ecs::null_entity;
  }
  return true;
}

void Simulation::kick(ecs::Entity h, ecs::Entity ball) {
  if (!world_->has<Agent>(h)) {
    systems::attach_agent(*world_, h, ball, ecs::null_entity, action_sets_.at(world_->get<Person>(h).body.get()));
    world_->get<Agent>(h).throw_back = false;
    world_->get<Agent>(h).fetch = false;
  }
  systems::request_kick(*world_, h);
}

void Simulation::step(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) throw std::invalid_argument("step: seconds must be finite and >= 0");
  build();
  const auto steps = static_cast<long long>(std::llround(seconds / options_.fixed_dt));
  for (long long i = 0; i < steps; ++i) scheduler_.frame(*world_, options_.fixed_dt);
}

void Simulation::advance(double frame_seconds) {
  if (!(frame_seconds >= 0) || !std::isfinite(frame_seconds))
    throw std::invalid_argument("advance: frame_seconds must be finite and >= 0");
  build();
  scheduler_.frame(*world_, frame_seconds);
}

glm::vec3 Simulation::position(ecs::Entity h) const { return world_->get<RootTransform>(h).translation; }
float Simulation::heading(ecs::Entity h) const { return world_->get<RootTransform>(h).heading; }
WalkState Simulation::walk_state(ecs::Entity h) const { return systems::walk_state(*world_, h); }
glm::vec3 Simulation::hand_position(ecs::Entity h, Side side) const {
  return systems::palm_position(*world_, h, actions(h), side);
}
double Simulation::time() const {
  const ecs::Time* t = world_->try_resource<ecs::Time>();
  return t ? t->sim_time : 0.0;
}

}  // namespace simhuman
