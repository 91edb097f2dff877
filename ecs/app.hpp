// Plugins and the App that assembles a simulation from them.
//
// A plugin is a named bundle: the resources, event types, component hooks and
// systems of one concern (walking, posing, ball physics, the ball game's agents,
// rendering, a crowd). It puts its systems in named sets, so others order against
// the sets, never against its systems' names. An App is a World, a Scheduler and
// the plugins that have been added to it, in order:
//
//   ecs::App app({.threads = 2});
//   app.add_plugins(systems::default_plugins());      // locomotion, posing, physics, agents, ...
//   app.remove_plugin("agents");                      // theirs, not ours ...
//   app.add_plugin(std::make_shared<MyAgents>());     // ... in its place
//   app.scheduler().add("greet", Stage::FixedUpdate, greet).in_set(systems::sets::decide);
//   app.run_for(10.0);
//
// A plugin's build() runs once, when it is added; the App notes which systems it
// registered, so remove_plugin takes exactly those out again (resources and event
// queues stay: other code may hold references to them). A plugin may name the
// plugins it needs; adding it without them is an error that names them.
#pragma once
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ecs/scheduler.hpp"
#include "ecs/world.hpp"

namespace simhuman::ecs {

class App;

class Plugin {
 public:
  virtual ~Plugin() = default;
  /// Unique within an App ("locomotion", "physics", ...).
  virtual std::string name() const = 0;
  /// Names of plugins that must be added before this one.
  virtual std::vector<std::string> dependencies() const { return {}; }
  /// Adds the plugin's resources, events, hooks and systems.
  virtual void build(App& app) = 0;
};

/// A plugin made of a name and a function, for small bundles and tests.
class FunctionPlugin final : public Plugin {
 public:
  FunctionPlugin(std::string name, std::function<void(App&)> build, std::vector<std::string> dependencies = {})
      : name_(std::move(name)), build_(std::move(build)), dependencies_(std::move(dependencies)) {}
  std::string name() const override { return name_; }
  std::vector<std::string> dependencies() const override { return dependencies_; }
  void build(App& app) override { build_(app); }

 private:
  std::string name_;
  std::function<void(App&)> build_;
  std::vector<std::string> dependencies_;
};

class App {
 public:
  /// An App with its own World.
  explicit App(Scheduler::Options options = {});
  /// An App driving an existing World (which must outlive it).
  explicit App(World& world, Scheduler::Options options = {});
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  World& world() { return *world_; }
  const World& world() const { return *world_; }
  Scheduler& scheduler() { return scheduler_; }

  /// Adds a plugin and builds it now. Throws ecs::Error when one of that name is
  /// already there or a dependency is missing; a plugin whose build throws leaves
  /// no system behind.
  App& add_plugin(std::shared_ptr<Plugin> plugin);
  template <typename P, typename... Args>
  App& add_plugin(Args&&... args) {
    return add_plugin(std::make_shared<P>(std::forward<Args>(args)...));
  }
  App& add_plugins(const std::vector<std::shared_ptr<Plugin>>& plugins);
  /// Takes a plugin's systems out; false if no plugin has that name. Throws when
  /// another plugin depends on it.
  bool remove_plugin(const std::string& name);
  /// Removes the plugin of that name and adds `plugin` instead. The replacement
  /// satisfies dependencies on the old name only if it has the same name.
  App& replace_plugin(const std::string& name, std::shared_ptr<Plugin> plugin);
  bool has_plugin(const std::string& name) const;
  /// The plugin of that name, or null.
  Plugin* plugin(const std::string& name) const;
  /// The plugins' names, in the order they were added.
  std::vector<std::string> plugins() const;
  /// The systems a plugin registered.
  std::vector<std::string> systems_of(const std::string& plugin) const;

  /// The resource T, created from args when the world has none yet.
  template <typename T, typename... Args>
  T& init_resource(Args&&... args) {
    if (T* r = world_->try_resource<T>()) return *r;
    return world_->emplace_resource<T>(std::forward<Args>(args)...);
  }
  /// Registers the event type E (see Scheduler::add_event).
  template <typename E>
  Events<E>& add_event() {
    return scheduler_.add_event<E>(*world_);
  }

  /// One frame of `real_dt` seconds (Scheduler::frame).
  FrameReport frame(double real_dt) { return scheduler_.frame(*world_, real_dt); }
  /// Whole fixed steps covering `seconds` of simulated time, one frame each.
  void run_for(double seconds);

 private:
  struct Entry {
    std::shared_ptr<Plugin> plugin;
    std::vector<std::string> systems;
  };
  std::unique_ptr<World> owned_;
  World* world_;
  Scheduler scheduler_;
  std::vector<Entry> plugins_;
};

}  // namespace simhuman::ecs
