// The embedding facade: the dissertation's Person interface (Table 6.1: load a
// human, initWalk, stopWalk, initRotation, prepareDraw) grown into a small class
// for programs that want simulated humans without learning the ECS first.
//
//   simhuman::Simulation sim;                         // a room, gravity, the default plugins
//   auto man = sim.add_human("data/man.dat", {0, 0, -1.6f});
//   sim.walk(man);                                    // walks forward until stop()
//   sim.step(2.0);                                    // two seconds of every system
//   sim.turn(man, 1.5708f);                           // on the planted foot
//   sim.go_to(man, {1, 0, 2});                        // walks there and stops
//   sim.reach(man, {0.3f, 1.2f, 0.0f});               // IK, a little each step
//   sim.app();                                        // plugins, the world and the scheduler, to extend it
//
// Underneath it is an ecs::App assembled from plugins (systems/plugins.hpp); the
// systems are registered when the Simulation is made, so scheduler().order() and
// scheduler().build() work before the first step. Every verb throws ecs::Error
// (and only that) for an entity it cannot act on or a bad value, naming the verb.
#pragma once
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "components/agent.hpp"
#include "components/body_asset.hpp"
#include "components/physics.hpp"
#include "components/walk.hpp"
#include "ecs/app.hpp"
#include "ecs/scheduler.hpp"
#include "ecs/world.hpp"

namespace simhuman {

struct SimulationOptions {
  double fixed_dt = 1.0 / 60;  ///< seconds per simulation step
  unsigned threads = 1;        ///< worker threads including the caller (0: all cores)
  std::filesystem::path
      data_dir;      ///< postures (rest, walk1, walk2, side1, side2, throw, kick .pos); empty: next to each model
  bool room = true;  ///< add the dissertation's room (8 m x 8 m, the floor and four walls)
  double room_half_x = 4, room_half_z = 4;
  /// The plugins to assemble from; empty: systems::default_plugins(). Add, remove
  /// or replace them later through app().
  std::vector<std::shared_ptr<ecs::Plugin>> plugins;
  /// Ambiguous system orders throw at build instead of being ordered by registration.
  bool strict = false;
};

class Simulation {
 public:
  explicit Simulation(SimulationOptions options = {});
  /// Drives an existing world (for instance one built from a scene file); the room
  /// option is ignored: the world is assumed to have its planes.
  Simulation(ecs::World& world, SimulationOptions options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  ecs::World& world() { return app_.world(); }
  const ecs::World& world() const { return app_.world(); }
  ecs::Scheduler& scheduler() { return app_.scheduler(); }
  ecs::App& app() { return app_; }

  /// Loads a human (.dat joint file or .wrl) standing at `position` (floor, m) facing
  /// `heading` (radians about +Y, 0 = +Z), ready to walk, reach and act. Bodies are
  /// loaded once per file. Throws with the file named when it cannot be read.
  ecs::Entity add_human(const std::filesystem::path& model, glm::vec3 position, float heading = 0);
  /// Makes an already spawned person (one of a scene's) able to act: skeleton,
  /// walker and actions, with the postures read from `data_dir` (or options).
  void make_actor(ecs::Entity person, const std::filesystem::path& data_dir = {});
  /// A ball (defaults: a size-5 football).
  ecs::Entity add_ball(glm::dvec3 position, glm::dvec3 velocity = {}, const RigidBall& ball = {});
  /// Two humans throw `ball` to each other for ever (the dissertation's demo).
  void play_catch(ecs::Entity a, ecs::Entity b, ecs::Entity ball);

  /// Removes a human and everything that belongs to it (joints, agent, destination):
  /// a ball in its hand drops, a partner's agent stops playing with it, a ball on
  /// its way to it counts as dropped when it lands.
  void remove_human(ecs::Entity human);

  // Table 6.1, grown up. Each throws ecs::Error for an entity that is not an actor.
  void walk(ecs::Entity human);  ///< forward, until stop()
  void walk_backward(ecs::Entity human);
  void step_sideways(ecs::Entity human, Side side);
  void stop(ecs::Entity human);
  void turn(ecs::Entity human, float radians);  ///< + turns left; on the planted foot, > 90° in two
  void reach(ecs::Entity human, glm::vec3 target, Side side = Side::right, bool bend = false);
  void stop_reaching(ecs::Entity human);
  void look_at(ecs::Entity human, glm::vec3 point);
  /// Takes the ball in the hand if the palm is within 0.25 m of it; returns whether it did.
  bool grasp(ecs::Entity human, ecs::Entity ball, Side side = Side::right);
  void kick(ecs::Entity human, ecs::Entity ball);  ///< a right-foot kick (needs an agent: play_catch or this adds one)
  /// Walks to a floor point and stops within `radius` (m) of it (the steering
  /// plugin; a GoalReached event says when); an agent playing the game overrides it.
  void go_to(ecs::Entity human, glm::vec3 point, float radius = 0.25f);
  /// Turns on the spot (or at the next footfall) to face `heading` (radians about +Y, 0 = +Z).
  void face(ecs::Entity human, float heading);
  /// Sets the walking speed (m/s, within the body's range: 0.4 .. 2.2 free-walking
  /// speeds): step length and cadence both change, as people's do (speed ∝
  /// step × cadence, each scaled by the square root of the ratio). Taken up at the next step.
  void set_speed(ecs::Entity human, float metres_per_second);
  /// Calls `fn(const E&)` for every event of type E from now on (BallCaught,
  /// GoalReached, Footfall, ... in components/events.hpp, or your own registered
  /// with app().add_event<E>()), once per frame, so none is missed however long a
  /// step() is (an EventCursor read after step() sees only the last two frames').
  template <typename E, typename F>
  void on(F fn) {
    app_.add_event<E>();
    const std::string name = "on." + std::string(ecs::type_name<E>()) + "." + std::to_string(++subscriptions_);
    scheduler().add(name, ecs::Stage::Update, [fn = std::move(fn)](ecs::EventReader<E> events) mutable {
      events.each([&](const E& e) { fn(e); });
    });
  }
  /// Runs every system for `seconds` of simulated time (whole fixed steps).
  void step(double seconds);
  /// Runs the schedule for one display frame of `frame_seconds` (a viewer's or a
  /// video's): as many fixed steps as are due, the fixed-step accumulator keeping
  /// the remainder for the next frame.
  void advance(double frame_seconds);

  // What a program asks back.
  glm::vec3 position(ecs::Entity human) const;
  float heading(ecs::Entity human) const;
  WalkState walk_state(ecs::Entity human) const;
  glm::vec3 hand_position(ecs::Entity human, Side side) const;
  /// A joint's centre in world space (m), by the joint's name in the body ("Head",
  /// "Left_Foot", ...; info lists them), as the skeleton last computed it.
  glm::vec3 joint_position(ecs::Entity human, std::string_view joint) const;
  /// Walking speed (m/s) the walker is set to.
  float speed(ecs::Entity human) const;
  double time() const;

 private:
  const ActionSet& actions(ecs::Entity human) const;

  SimulationOptions options_;
  ecs::App app_;
  ecs::World* world_;
  int subscriptions_ = 0;
  std::map<std::filesystem::path, std::shared_ptr<const BodyAsset>> bodies_;
  std::map<const BodyAsset*, std::shared_ptr<const GaitAsset>> gaits_;
  std::map<const BodyAsset*, std::shared_ptr<const ActionSet>> action_sets_;
};

}  // namespace simhuman
