// Deferred structural changes. Systems record spawn / destroy / add / remove /
// set_parent here while they iterate, and the buffer is applied later at a defined
// point (the scheduler applies every system's buffer at the end of its stage, in
// the stage's deterministic system order).
//
//   CommandBuffer cmd;
//   Entity ball = cmd.spawn();              // a placeholder, resolved on apply
//   cmd.add(ball, Position{0, 2, 0});
//   cmd.set_parent(ball, hand);
//   cmd.apply(world);
//
// A placeholder from spawn() is only meaningful to the buffer that made it. Commands
// that target an entity that is no longer alive when applied are skipped (two
// systems may both decide to destroy the same ball); skipped() counts them. add()
// replaces an existing component (set semantics), so order of application decides.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "ecs/world.hpp"

namespace simhuman::ecs {

class CommandBuffer {
 public:
  CommandBuffer() = default;
  CommandBuffer(const CommandBuffer&) = delete;
  CommandBuffer& operator=(const CommandBuffer&) = delete;
  CommandBuffer(CommandBuffer&&) noexcept;
  CommandBuffer& operator=(CommandBuffer&&) noexcept;
  ~CommandBuffer();

  /// Records the creation of an entity; returns a placeholder handle usable in
  /// later commands of this buffer.
  Entity spawn();
  /// Records the destruction of e and its descendants (World::destroy).
  void destroy(Entity e);
  /// Records the destruction of e and all its descendants.
  void destroy_recursive(Entity e);
  /// Records adding (or replacing) a component.
  template <typename T>
  void add(Entity e, T value) {
    using U = std::remove_cvref_t<T>;
    emplace_command<AddCommand<U>>(e, std::move(value));
  }
  /// Records removing a component (no-op if absent when applied).
  template <typename T>
  void remove(Entity e) {
    emplace_command<RemoveCommand<T>>(e);
  }
  /// Records a hierarchy link (parent may be a placeholder too, or null to detach).
  void set_parent(Entity child, Entity parent);
  /// Records an arbitrary structural edit, run with the world at apply time (for
  /// compound spawns whose components refer to the entities they create).
  void run(std::function<void(World&)> fn) { emplace_command<RunCommand>(std::move(fn)); }

  /// Applies every command in recording order, then clears the buffer. If a command
  /// throws, the commands before it stay applied, the rest are dropped, and the
  /// exception propagates.
  void apply(World& world);
  /// Drops every recorded command.
  void clear();
  std::size_t size() const { return commands_.size(); }
  bool empty() const { return commands_.empty(); }
  /// Commands skipped by the last apply because their entity was no longer alive.
  std::size_t skipped() const { return skipped_; }
  /// True if e is a placeholder made by spawn().
  static bool is_placeholder(Entity e) { return e.generation == kPlaceholderGeneration; }

 private:
  static constexpr std::uint32_t kPlaceholderGeneration = 0xFFFFFFFFu;

  struct Command {
    virtual ~Command() = default;
    // Returns false if skipped because the target was not alive.
    virtual bool apply(World& w, std::vector<Entity>& spawned) = 0;
  };
  static Entity resolve(Entity e, std::vector<Entity>& spawned) {
    return is_placeholder(e) ? (e.index < spawned.size() ? spawned[e.index] : null_entity) : e;
  }
  template <typename T>
  struct AddCommand final : Command {
    AddCommand(Entity e, T v) : target(e), value(std::move(v)) {}
    bool apply(World& w, std::vector<Entity>& spawned) override {
      const Entity e = resolve(target, spawned);
      if (!w.alive(e)) return false;
      w.set<T>(e, std::move(value));
      return true;
    }
    Entity target;
    T value;
  };
  template <typename T>
  struct RemoveCommand final : Command {
    explicit RemoveCommand(Entity e) : target(e) {}
    bool apply(World& w, std::vector<Entity>& spawned) override {
      const Entity e = resolve(target, spawned);
      if (!w.alive(e)) return false;
      w.remove<T>(e);
      return true;
    }
    Entity target;
  };
  struct RunCommand final : Command {
    explicit RunCommand(std::function<void(World&)> f) : fn(std::move(f)) {}
    bool apply(World& w, std::vector<Entity>&) override {
      fn(w);
      return true;
    }
    std::function<void(World&)> fn;
  };
  struct SpawnCommand;
  struct DestroyCommand;
  struct SetParentCommand;

  // Commands live in 16 KiB blocks that never move, so recording is a bump of a
  // pointer, not an allocation per command.
  template <typename C, typename... Args>
  void emplace_command(Args&&... args) {
    static_assert(alignof(C) <= alignof(std::max_align_t));
    void* mem = allocate(sizeof(C));
    commands_.push_back(new (mem) C(std::forward<Args>(args)...));
  }
  void* allocate(std::size_t bytes);

  struct Block {
    std::unique_ptr<std::byte[]> data;
    std::size_t size = 0;
    std::size_t used = 0;
  };
  std::vector<Block> blocks_;
  std::vector<Command*> commands_;
  std::uint32_t spawn_count_ = 0;
  std::size_t skipped_ = 0;
};

}  // namespace simhuman::ecs
