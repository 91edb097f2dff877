// The embedding facade: the dissertation's Person interface (Table 6.1: load a
// human, initWalk, stopWalk, initRotation, prepareDraw) grown into a small class
// for programs that want simulated humans without learning the ECS first.
//
//   simhuman::Simulation sim;                         // a room, gravity, all systems
//   auto man = sim.add_human("data/man.dat", {0, 0, -1.6f});
//   sim.walk(man);                                    // walks forward until stop()
//   sim.step(2.0);                                    // two seconds of every system
//   sim.turn(man, 1.5708f);                           // on the planted foot
//   sim.reach(man, {0.3f, 1.2f, 0.0f});               // IK, a little each step
//   sim.world();                                      // the ECS world, to add your own systems
//
// Everything it does is plain ECS underneath (see systems/agent.hpp for the
// schedule): world() and scheduler() are there to extend it.
#pragma once
#include <filesystem>
#include <map>
#include <memory>

#include <glm/vec3.hpp>

#include "components/agent.hpp"
#include "components/body_asset.hpp"
#include "components/physics.hpp"
#include "components/walk.hpp"
#include "ecs/scheduler.hpp"
#include "ecs/world.hpp"

namespace simhuman {

struct SimulationOptions {
  double fixed_dt = 1.0 / 60;      ///< seconds per simulation step
  unsigned threads = 1;            ///< worker threads including the caller (0: all cores)
  std::filesystem::path data_dir;  ///< postures (rest, walk1, walk2, side1, side2, throw, kick .pos); empty: next to each model
  bool room = true;                ///< add the dissertation's room (8 m x 8 m, the floor and four walls)
  double room_half_x = 4, room_half_z = 4;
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

  ecs::World& world() { return *world_; }
  ecs::Scheduler& scheduler() { return scheduler_; }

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

  // Table 6.1, grown up. Each throws ecs::Error for an entity that is not an actor.
  void walk(ecs::Entity human);                  ///< forward, until stop()
  void walk_backward(ecs::Entity human);
  void step_sideways(ecs::Entity human, Side side);
  void stop(ecs::Entity human);
  void turn(ecs::Entity human, float radians);  ///< + turns left; on the planted foot, > 90° in two
  void reach(ecs::Entity human, glm::vec3 target, Side side = Side::right, bool bend = false);
  void stop_reaching(ecs::Entity human);
  void look_at(ecs::Entity human, glm::vec3 point);
  /// Takes the ball in the hand if the palm is within 0.25 m of it; returns whether it did.
  bool grasp(ecs::Entity human, ecs::Entity ball, Side side = Side::right);
  void kick(ecs::Entity human, ecs::Entity ball);   ///< a right-foot kick (needs an agent: play_catch or this adds one)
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
  double time() const;

 private:
  void build();
  const ActionSet& actions(ecs::Entity human) const;

  std::unique_ptr<ecs::World> owned_;
  ecs::World* world_;
  SimulationOptions options_;
  ecs::Scheduler scheduler_;
  bool built_ = false;
  std::map<std::filesystem::path, std::shared_ptr<const BodyAsset>> bodies_;
  std::map<const BodyAsset*, std::shared_ptr<const GaitAsset>> gaits_;
  std::map<const BodyAsset*, std::shared_ptr<const ActionSet>> action_sets_;
};

}  // namespace simhuman
