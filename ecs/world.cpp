// World: entity slots, destruction, owning groups and hierarchy bookkeeping.
#include "ecs/world.hpp"

#include <sstream>

namespace simhuman::ecs {

namespace {
// Generations skip 0xFFFFFFFF: CommandBuffer uses it to mark not-yet-spawned entities.
constexpr std::uint32_t kReservedGeneration = 0xFFFFFFFFu;
}  // namespace

World::~World() {
  // Storages may hold components whose destructors look at resources; drop
  // components first, then resources, in reverse creation order.
  active_pools_.clear();
  groups_.clear();
  pools_.clear();
  while (!resources_.empty()) resources_.pop_back();
}

Entity World::create() {
  check_structural();
  if (!free_.empty()) {
    const std::uint32_t i = free_.back();
    free_.pop_back();
    live_[i] = 1;
    return Entity{i, generations_[i]};
  }
  if (generations_.size() >= Entity::kNullIndex) throw Error("entity table full (2^32 - 1 slots)");
  const auto i = static_cast<std::uint32_t>(generations_.size());
  generations_.push_back(0);
  live_.push_back(1);
  return Entity{i, 0};
}

void World::destroy(Entity e) {
  check_structural();
  if (!alive(e)) throw Error("cannot destroy " + describe(e));
  // The whole subtree goes, leaves first, so no destroy has to orphan anything.
  std::vector<Entity> all{e};
  for (std::size_t k = 0; k < all.size(); ++k)
    for (Entity c : children(all[k])) all.push_back(c);
  for (auto it = all.rbegin(); it != all.rend(); ++it)
    if (alive(*it)) destroy_one(*it);  // a hook may already have destroyed it
}

void World::destroy_one(Entity e) {
  if (!remove_hooks_.empty()) {
    std::vector<TypeId> hooked;
    for (PoolBase* p : active_pools_)
      if (p->id() < remove_hooks_.size() && !remove_hooks_[p->id()].empty() && p->contains(e))
        hooked.push_back(p->id());
    for (TypeId id : hooked) run_hooks(remove_hooks_, id, e);
    if (!alive(e)) return;
  }
  if (has<Parent>(e) || has<Children>(e)) {
    // Children left by a hook become roots; then leave the parent's list.
    std::vector<Entity> kids(children(e).begin(), children(e).end());
    for (Entity c : kids) detach(c);
    detach(e);
    if (auto* s = find_storage<Children>(); s && s->contains(e)) s->erase(e);
  }
  for (PoolBase* p : active_pools_)
    if (p->contains(e)) p->erase(e);
  live_[e.index] = 0;
  std::uint32_t& g = generations_[e.index];
  g = (g + 1 == kReservedGeneration) ? 0 : g + 1;
  free_.push_back(e.index);
}

void World::clear() {
  check_structural();
  if (!remove_hooks_.empty()) {
    // Hooks see every component that goes; what they create meanwhile goes too.
    std::vector<std::pair<TypeId, Entity>> hooked;
    for (PoolBase* p : active_pools_)
      if (p->id() < remove_hooks_.size() && !remove_hooks_[p->id()].empty())
        for (Entity e : p->entities()) hooked.emplace_back(p->id(), e);
    for (const auto& [id, e] : hooked)
      if (alive(e)) run_hooks(remove_hooks_, id, e);
  }
  for (PoolBase* p : active_pools_) p->clear();
  free_.clear();
  for (std::uint32_t i = static_cast<std::uint32_t>(generations_.size()); i-- > 0;) {
    if (live_[i]) {
      live_[i] = 0;
      std::uint32_t& g = generations_[i];
      g = (g + 1 == kReservedGeneration) ? 0 : g + 1;
    }
    free_.push_back(i);
  }
  ++hierarchy_version_;
}

void World::add_hook(std::vector<std::vector<Hook>>& table, TypeId id, Hook hook) {
  if (!hook) throw Error("a hook needs a function");
  if (id >= table.size()) table.resize(id + 1);
  table[id].push_back(std::move(hook));
}

void World::run_hooks(const std::vector<std::vector<Hook>>& table, TypeId id, Entity e) {
  if (id >= table.size() || table[id].empty()) return;
  // Copied on purpose: a hook may add another hook of the same type.
  const std::vector<Hook> hooks = table[id];  // NOLINT(performance-unnecessary-copy-initialization)
  for (const Hook& h : hooks)
    if (alive(e)) h(*this, e);
}

Group& World::make_group(std::vector<PoolBase*> pools) {
  std::sort(pools.begin(), pools.end());
  if (std::adjacent_find(pools.begin(), pools.end()) != pools.end())
    throw Error("a group lists the same component type twice");
  for (const auto& g : groups_) {
    std::vector<PoolBase*> theirs = g->pools;
    std::sort(theirs.begin(), theirs.end());
    if (theirs == pools) return *g;
  }
  for (PoolBase* p : pools)
    if (p->group()) throw Error("component " + std::string(p->name()) + " is already owned by another group");
  auto g = std::make_unique<Group>();
  g->pools = pools;
  for (PoolBase* p : pools) p->group_ = g.get();
  // Pack the entities that already match.
  PoolBase* smallest = pools[0];
  for (PoolBase* p : pools)
    if (p->size() < smallest->size()) smallest = p;
  const std::vector<Entity> candidates(smallest->entities().begin(), smallest->entities().end());
  for (Entity e : candidates) smallest->enter_group(e);
  groups_.push_back(std::move(g));
  return *groups_.back();
}

void World::detach(Entity child) {
  Storage<Parent>* ps = find_storage<Parent>();
  Parent* p = ps ? ps->try_get(child) : nullptr;
  if (!p) return;
  Storage<Children>& cs = storage<Children>();
  if (Children* c = cs.try_get(p->entity)) {
    auto& v = c->entities;
    v.erase(std::find(v.begin(), v.end(), child));
    if (v.empty()) cs.erase(p->entity);
  }
  ps->erase(child);
  ++hierarchy_version_;
}

void World::set_parent(Entity child, Entity parent) {
  check_structural();
  if (!alive(child)) throw Error("set_parent: child is " + describe(child));
  if (!parent.is_null() && !alive(parent)) throw Error("set_parent: parent is " + describe(parent));
  if (child == parent) throw Error("set_parent: an entity cannot be its own parent");
  for (Entity a = parent; !a.is_null(); a = this->parent(a))
    if (a == child) throw Error("set_parent: " + describe(parent) + " is a descendant of " + describe(child));
  if (this->parent(child) == parent) return;
  detach(child);
  if (parent.is_null()) return;
  storage<Parent>().emplace(child, Parent{parent});
  Storage<Children>& cs = storage<Children>();
  if (Children* c = cs.try_get(parent))
    c->entities.push_back(child);
  else
    cs.emplace(parent, Children{{child}});
  ++hierarchy_version_;
}

const std::vector<Entity>& World::hierarchy_order() const {
  if (hierarchy_built_.load(std::memory_order_acquire) == hierarchy_version_) return hierarchy_order_;
  std::lock_guard lock(hierarchy_mutex_);
  if (hierarchy_built_.load(std::memory_order_relaxed) == hierarchy_version_) return hierarchy_order_;
  hierarchy_order_.clear();
  const Storage<Children>* cs = find_storage<Children>();
  const Storage<Parent>* ps = find_storage<Parent>();
  if (cs) {
    hierarchy_order_.reserve(cs->size() + (ps ? ps->size() : 0));
    std::vector<Entity> stack;
    for (Entity root : cs->entities()) {
      if (ps && ps->contains(root)) continue;
      stack.push_back(root);
      while (!stack.empty()) {
        const Entity e = stack.back();
        stack.pop_back();
        hierarchy_order_.push_back(e);
        if (const Children* c = cs->try_get(e))
          for (auto it = c->entities.rbegin(); it != c->entities.rend(); ++it) stack.push_back(*it);
      }
    }
  }
  hierarchy_built_.store(hierarchy_version_, std::memory_order_release);
  return hierarchy_order_;
}

std::string World::describe(Entity e) const {
  std::ostringstream os;
  os << e;
  if (e.is_null())
    os << " (null)";
  else if (e.index >= generations_.size())
    os << " (never created)";
  else if (!alive(e))
    os << " (destroyed: stale handle)";
  return os.str();
}

void World::throw_missing(Entity e, std::string_view what) const {
  if (!alive(e)) throw Error("cannot access " + std::string(what) + " of " + describe(e));
  throw Error(describe(e) + " has no " + std::string(what));
}

}  // namespace simhuman::ecs
