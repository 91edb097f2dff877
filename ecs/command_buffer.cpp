// CommandBuffer: the non-template commands and the block allocator.
#include "ecs/command_buffer.hpp"

namespace simhuman::ecs {

struct CommandBuffer::SpawnCommand final : Command {
  bool apply(World& w, std::vector<Entity>& spawned) override {
    spawned.push_back(w.create());
    return true;
  }
};

struct CommandBuffer::DestroyCommand final : Command {
  DestroyCommand(Entity e, bool r) : target(e), recursive(r) {}
  bool apply(World& w, std::vector<Entity>& spawned) override {
    const Entity e = resolve(target, spawned);
    if (!w.alive(e)) return false;
    if (recursive)
      w.destroy_recursive(e);
    else
      w.destroy(e);
    return true;
  }
  Entity target;
  bool recursive;
};

struct CommandBuffer::SetParentCommand final : Command {
  SetParentCommand(Entity c, Entity p) : child(c), parent(p) {}
  bool apply(World& w, std::vector<Entity>& spawned) override {
    const Entity c = resolve(child, spawned);
    const Entity p = resolve(parent, spawned);
    if (!w.alive(c) || (!parent.is_null() && !w.alive(p))) return false;
    w.set_parent(c, p);
    return true;
  }
  Entity child, parent;
};

CommandBuffer::CommandBuffer(CommandBuffer&& o) noexcept
    : blocks_(std::move(o.blocks_)),
      commands_(std::move(o.commands_)),
      spawn_count_(std::exchange(o.spawn_count_, 0)),
      skipped_(o.skipped_) {}

CommandBuffer& CommandBuffer::operator=(CommandBuffer&& o) noexcept {
  if (this != &o) {
    clear();
    blocks_ = std::move(o.blocks_);
    commands_ = std::move(o.commands_);
    spawn_count_ = std::exchange(o.spawn_count_, 0);
    skipped_ = o.skipped_;
  }
  return *this;
}

CommandBuffer::~CommandBuffer() { clear(); }

void* CommandBuffer::allocate(std::size_t bytes) {
  constexpr std::size_t kAlign = alignof(std::max_align_t);
  bytes = (bytes + kAlign - 1) & ~(kAlign - 1);
  if (blocks_.empty() || blocks_.back().used + bytes > blocks_.back().size) {
    const std::size_t size = std::max<std::size_t>(16384, bytes);
    blocks_.push_back(Block{std::make_unique<std::byte[]>(size), size, 0});
  }
  Block& b = blocks_.back();
  void* p = b.data.get() + b.used;
  b.used += bytes;
  return p;
}

Entity CommandBuffer::spawn() {
  emplace_command<SpawnCommand>();
  return Entity{spawn_count_++, kPlaceholderGeneration};
}

void CommandBuffer::destroy(Entity e) { emplace_command<DestroyCommand>(e, false); }
void CommandBuffer::destroy_recursive(Entity e) { emplace_command<DestroyCommand>(e, true); }
void CommandBuffer::set_parent(Entity child, Entity parent) { emplace_command<SetParentCommand>(child, parent); }

void CommandBuffer::apply(World& world) {
  std::vector<Entity> spawned;
  spawned.reserve(spawn_count_);
  skipped_ = 0;
  try {
    for (Command* c : commands_) {
      if (!c->apply(world, spawned)) ++skipped_;
    }
  } catch (...) {
    clear();
    throw;
  }
  clear();
}

void CommandBuffer::clear() {
  for (Command* c : commands_) c->~Command();
  commands_.clear();
  spawn_count_ = 0;
  // Keep one block for the next round of recording.
  if (blocks_.size() > 1) blocks_.erase(blocks_.begin() + 1, blocks_.end());
  if (!blocks_.empty()) blocks_.front().used = 0;
}

}  // namespace simhuman::ecs
