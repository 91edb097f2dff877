// The framework's plugins: each bundles the resources, events and systems of one
// concern and puts its systems in the pipeline's sets (systems/sets.hpp).
//
//   plugin        systems (set)                                           needs
//   locomotion    walk (Locomotion), walk.foot_skate (Measure)            -
//   posing        keyframes, keyframes.root, reach, reach.root, look (Posing),
//                 skeleton (Skeleton)                                     -
//   physics       physics.track_limbs, .follow_grasp, .step (Physics;     -
//                 the set runs only while some entity has a RigidBall)
//   steering      steer (Steer): walks people with a Destination there    locomotion
//   agents        agents (Plan), catch (Interact), game.stats (Record)    locomotion, posing, physics
//   diagnostics   limits (Measure)                                        -
//
// default_plugins() is all six, in that order; the Simulation facade, the CLI and
// the viewer assemble themselves from it. To use your own agents instead of ours:
//
//   ecs::App app;
//   app.add_plugins(systems::default_plugins());
//   app.replace_plugin("agents", std::make_shared<MyAgents>());
//
// Events each registers (components/events.hpp): locomotion Footfall; physics
// Contact; steering GoalReached; agents BallThrown, BallCaught, BallDropped,
// BallPickedUp, BallKicked.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "ecs/app.hpp"
#include "systems/sets.hpp"

namespace simhuman::systems {

class LocomotionPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "locomotion"; }
  void build(ecs::App& app) override;
};

class PosingPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "posing"; }
  void build(ecs::App& app) override;
};

class PhysicsPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "physics"; }
  void build(ecs::App& app) override;
};

class SteeringPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "steering"; }
  std::vector<std::string> dependencies() const override { return {"locomotion"}; }
  void build(ecs::App& app) override;
};

class AgentsPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "agents"; }
  std::vector<std::string> dependencies() const override { return {"locomotion", "posing", "physics"}; }
  void build(ecs::App& app) override;
};

class DiagnosticsPlugin final : public ecs::Plugin {
 public:
  std::string name() const override { return "diagnostics"; }
  void build(ecs::App& app) override;
};

/// locomotion, posing, physics, steering, agents, diagnostics.
std::vector<std::shared_ptr<ecs::Plugin>> default_plugins();

}  // namespace simhuman::systems
