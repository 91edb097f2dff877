// The world: entities, one storage per component type, owning groups, resources
// (typed singletons) and entity hierarchies. Everything a system touches lives here.
//
//   World w;
//   Entity e = w.create(Position{0, 1, 0}, Velocity{1, 0, 0});
//   w.each<Position, const Velocity>([&](Position& p, const Velocity& v) { p.x += v.x * dt; });
//
// Structural changes (create, destroy, add, set on a missing component, remove,
// set_parent) are refused with ecs::Error while a query is iterating; record them in
// a CommandBuffer instead. Lookups and queries never create storages, so queries of
// distinct component types may run on several threads at once (the scheduler's job).
#pragma once
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "ecs/entity.hpp"
#include "ecs/error.hpp"
#include "ecs/hash.hpp"
#include "ecs/memory.hpp"
#include "ecs/storage.hpp"
#include "ecs/type_id.hpp"

namespace simhuman::ecs {

/// Query filter: entities that have any of Us are skipped.
template <typename... Us>
struct Exclude {};
template <typename... Us>
inline constexpr Exclude<Us...> exclude{};

/// Hierarchy link of a child entity; written only through World::set_parent.
struct Parent {
  Entity entity;  ///< the parent
};
/// The children of an entity, in the order they were attached.
struct Children {
  std::vector<Entity> entities;
};

template <typename... Ts>
class View;

class World {
 public:
  World() = default;
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  // ---- entities -------------------------------------------------------------
  /// Creates an entity with no components.
  Entity create();
  /// Creates an entity with the given components.
  template <typename... Ts>
  Entity create(Ts&&... components) {
    static_assert(((!std::is_same_v<std::remove_cvref_t<Ts>, Parent> &&
                    !std::is_same_v<std::remove_cvref_t<Ts>, Children>) && ...),
                  "use World::set_parent to build hierarchies");
    const Entity e = create();
    // A new entity has no components yet: emplace without the checks add() makes.
    (storage<std::remove_cvref_t<Ts>>().emplace(e, std::forward<Ts>(components)), ...);
    return e;
  }
  /// Destroys e and all its components; its children become roots. Throws on a stale handle.
  void destroy(Entity e);
  /// Destroys e and, depth first, every descendant.
  void destroy_recursive(Entity e);
  bool alive(Entity e) const {
    return e.index < generations_.size() && generations_[e.index] == e.generation &&
           live_[e.index];
  }
  /// Number of live entities.
  std::size_t size() const { return generations_.size() - free_.size(); }
  /// Destroys every entity (resources stay).
  void clear();

  // ---- components -----------------------------------------------------------
  /// Adds a component; throws if e is stale or already has one.
  template <typename T, typename... Args>
  T& add(Entity e, Args&&... args) {
    static_assert(!std::is_same_v<T, Parent> && !std::is_same_v<T, Children>,
                  "use World::set_parent to build hierarchies");
    check_structural();
    check_alive(e, type_name<T>());
    Storage<T>& s = storage<T>();
    if (s.contains(e)) throw Error(describe(e) + " already has a " + std::string(type_name<T>()));
    return s.emplace(e, std::forward<Args>(args)...);
  }
  /// Adds or replaces a component.
  template <typename T>
  T& set(Entity e, T value) {
    if (T* p = try_get<T>(e)) return *p = std::move(value);
    return add<T>(e, std::move(value));
  }
  /// Removes a component; returns false if e did not have one. Throws on a stale handle.
  template <typename T>
  bool remove(Entity e) {
    static_assert(!std::is_same_v<T, Parent> && !std::is_same_v<T, Children>,
                  "use World::set_parent(e, null_entity) to detach");
    check_structural();
    check_alive(e, type_name<T>());
    Storage<T>* s = find_storage<T>();
    if (!s || !s->contains(e)) return false;
    s->erase(e);
    return true;
  }
  /// The component of e; throws if e is stale or lacks it.
  template <typename T>
  T& get(Entity e) {
    if (T* p = try_get<T>(e)) return *p;
    throw_missing(e, type_name<T>());
  }
  template <typename T>
  const T& get(Entity e) const {
    if (const T* p = try_get<T>(e)) return *p;
    throw_missing(e, type_name<T>());
  }
  /// The component of e, or nullptr if e is stale or lacks it.
  template <typename T>
  T* try_get(Entity e) {
    Storage<std::remove_const_t<T>>* s = find_storage<std::remove_const_t<T>>();
    return s ? s->try_get(e) : nullptr;
  }
  template <typename T>
  const T* try_get(Entity e) const {
    const Storage<std::remove_const_t<T>>* s = find_storage<std::remove_const_t<T>>();
    return s ? s->try_get(e) : nullptr;
  }
  template <typename T>
  bool has(Entity e) const {
    const Storage<std::remove_const_t<T>>* s = find_storage<std::remove_const_t<T>>();
    return s && s->contains(e);
  }

  /// The storage of T, created on first use (a structural operation).
  template <typename T>
  Storage<T>& storage() {
    const TypeId id = type_id<T>();
    if (id >= pools_.size()) pools_.resize(id + 1);
    if (!pools_[id]) {
      check_structural();
      pools_[id] = std::make_unique<Storage<T>>();
      active_pools_.push_back(pools_[id].get());
    }
    return static_cast<Storage<T>&>(*pools_[id]);
  }
  /// The storage of T, or nullptr if no T was ever added.
  template <typename T>
  Storage<T>* find_storage() {
    const TypeId id = type_id<T>();
    return id < pools_.size() ? static_cast<Storage<T>*>(pools_[id].get()) : nullptr;
  }
  template <typename T>
  const Storage<T>* find_storage() const {
    const TypeId id = type_id<T>();
    return id < pools_.size() ? static_cast<const Storage<T>*>(pools_[id].get()) : nullptr;
  }

  /// Declares an owning group over Ts (at least two types): entities with all of
  /// them are kept packed at the front of each storage, which makes each<Ts...>()
  /// a walk over plain arrays. A type can be owned by one group only.
  template <typename... Ts>
  Group& group() {
    static_assert(sizeof...(Ts) >= 2, "a group needs at least two component types");
    check_structural();
    std::vector<PoolBase*> pools{&storage<std::remove_const_t<Ts>>()...};
    return make_group(std::move(pools));
  }

  // ---- queries --------------------------------------------------------------
  /// Calls f for every entity that has all of Ts, as f(Ts&...) or f(Entity, Ts&...).
  /// A const T in Ts gives f a const reference (a read; the scheduler uses this).
  ///
  /// Order: if an owning group covers exactly Ts, group order; otherwise the dense
  /// order of the smallest storage among Ts, which is insertion order except that a
  /// removal moves that storage's last entity into the hole. The same sequence of
  /// operations always gives the same order.
  template <typename... Ts, typename F>
  void each(F&& f) {
    each_range<Ts...>(Exclude<>{}, f, 0, SIZE_MAX);
  }
  template <typename... Ts, typename... Us, typename F>
  void each(Exclude<Us...> ex, F&& f) {
    each_range<Ts...>(ex, f, 0, SIZE_MAX);
  }

  /// The range-for form of each: `for (auto [e, p, v] : w.view<Position, const Velocity>())`.
  /// Convenient, but every step looks each component up; each() is the fast path.
  /// Structural changes are refused while the view object is alive.
  template <typename... Ts>
  View<Ts...> view() {
    return View<Ts...>(*this);
  }

  /// Number of positions a query over Ts walks (an upper bound on matches); with
  /// each_range this lets a caller split a query into chunks for several threads.
  template <typename... Ts>
  std::size_t query_extent() const {
    const Driver d = driver<Ts...>();
    return d.size;
  }
  /// Like each, restricted to driver positions [begin, end).
  template <typename... Ts, typename... Us, typename F>
  void each_range(Exclude<Us...>, F& f, std::size_t begin, std::size_t end);

  /// Counts entities matching the query.
  template <typename... Ts, typename... Us>
  std::size_t count(Exclude<Us...> ex = {}) {
    std::size_t n = 0;
    auto counter = [&n](Entity, const std::remove_const_t<Ts>&...) { ++n; };
    each_range<const std::remove_const_t<Ts>...>(ex, counter, 0, SIZE_MAX);
    return n;
  }

  // ---- hierarchy ------------------------------------------------------------
  /// Makes parent the parent of child (null_entity detaches). Refuses cycles.
  void set_parent(Entity child, Entity parent);
  /// The parent of e, or null_entity.
  Entity parent(Entity e) const {
    const Parent* p = try_get<Parent>(e);
    return p ? p->entity : null_entity;
  }
  /// The children of e in attachment order (empty if none).
  std::span<const Entity> children(Entity e) const {
    const Children* c = try_get<Children>(e);
    return c ? std::span<const Entity>(c->entities) : std::span<const Entity>();
  }
  /// Every entity that has a parent or children, each parent before its children
  /// (depth-first from each root, roots in the order they became roots). Cached and
  /// rebuilt in O(n) after the hierarchy changes; safe to call from several threads.
  const std::vector<Entity>& hierarchy_order() const;
  /// Calls f(Entity e, Entity parent, Ts&...) in hierarchy_order for entities with Ts.
  template <typename... Ts, typename F>
  void each_in_hierarchy(F&& f) {
    IterationGuard guard(*this);
    auto pools = std::make_tuple(find_storage<std::remove_const_t<Ts>>()...);
    if (((std::get<Storage<std::remove_const_t<Ts>>*>(pools) == nullptr) || ...)) return;
    for (Entity e : hierarchy_order()) {
      auto ptrs = std::make_tuple(std::get<Storage<std::remove_const_t<Ts>>*>(pools)->try_get(e)...);
      if (((std::get<std::remove_const_t<Ts>*>(ptrs) == nullptr) || ...)) continue;
      f(e, parent(e), *std::get<std::remove_const_t<Ts>*>(ptrs)...);
    }
  }

  // ---- resources ------------------------------------------------------------
  /// Creates (or replaces) the resource T.
  template <typename T, typename... Args>
  T& emplace_resource(Args&&... args) {
    const TypeId id = type_id<T>();
    if (id >= resources_.size()) resources_.resize(id + 1);
    std::shared_ptr<T> p;
    if constexpr (std::is_aggregate_v<T>)
      p = std::make_shared<T>(T{std::forward<Args>(args)...});
    else
      p = std::make_shared<T>(std::forward<Args>(args)...);
    T& ref = *p;
    resources_[id] = std::move(p);
    return ref;
  }
  /// The resource T; throws if absent.
  template <typename T>
  T& resource() {
    if (T* p = try_resource<T>()) return *p;
    throw Error("no resource of type " + std::string(type_name<T>()));
  }
  template <typename T>
  const T& resource() const {
    return const_cast<World*>(this)->resource<T>();
  }
  template <typename T>
  T* try_resource() {
    const TypeId id = type_id<std::remove_const_t<T>>();
    return id < resources_.size() ? static_cast<T*>(resources_[id].get()) : nullptr;
  }
  template <typename T>
  bool has_resource() const {
    return const_cast<World*>(this)->try_resource<T>() != nullptr;
  }
  template <typename T>
  void remove_resource() {
    const TypeId id = type_id<T>();
    if (id < resources_.size()) resources_[id].reset();
  }

  // ---- state fingerprint ----------------------------------------------------
  /// A 64-bit hash of the listed component types: every (entity, value) pair in
  /// entity-index order, so it depends on state only, not on storage order. Equal
  /// hashes after 1-thread and N-thread runs (or a replay) mean equal state.
  template <typename... Ts>
  std::uint64_t hash() const {
    Hasher h;
    h.u64(size());
    (hash_type<std::remove_const_t<Ts>>(h), ...);
    return h.value();
  }

  /// Formats a handle with its state, e.g. "Entity(3v1) (destroyed)".
  std::string describe(Entity e) const;

 private:
  template <typename... Vs>
  friend class View;
  struct IterationGuard {
    explicit IterationGuard(const World& w) : w_(w) { w_.iterating_.fetch_add(1, std::memory_order_relaxed); }
    ~IterationGuard() { w_.iterating_.fetch_sub(1, std::memory_order_relaxed); }
    const World& w_;
  };
  struct Driver {
    const SparseSet* set = nullptr;  // whose dense order is walked
    Group* group = nullptr;          // set when a group covers exactly the query
    std::size_t size = 0;
  };

  void check_structural() const {
    if (iterating_.load(std::memory_order_relaxed) != 0)
      throw Error("structural change while a query is iterating; record it in a CommandBuffer");
  }
  void check_alive(Entity e, std::string_view what) const {
    if (!alive(e))
      throw Error("cannot change " + std::string(what) + " of " + describe(e));
  }
  [[noreturn]] void throw_missing(Entity e, std::string_view what) const;
  Group& make_group(std::vector<PoolBase*> pools);
  void detach(Entity child);

  template <typename... Ts>
  Driver driver() const {
    const std::array<const PoolBase*, sizeof...(Ts)> pools{
        static_cast<const PoolBase*>(find_storage<std::remove_const_t<Ts>>())...};
    Driver d;
    for (const PoolBase* p : pools)
      if (!p) return d;
    Group* g = pools[0]->group();
    if (g && g->pools.size() == pools.size()) {
      bool exact = true;
      for (const PoolBase* p : pools) exact = exact && p->group() == g;
      if (exact) {
        d.set = pools[0];
        d.group = g;
        d.size = g->size;
        return d;
      }
    }
    d.set = pools[0];
    for (const PoolBase* p : pools)
      if (p->size() < d.set->size()) d.set = p;
    d.size = d.set->size();
    return d;
  }

  template <typename T>
  void hash_type(Hasher& h) const {
    h.str(type_name<T>());
    const Storage<T>* s = find_storage<T>();
    if (!s) {
      h.u64(0);
      return;
    }
    std::vector<std::uint32_t> idx(s->size());
    for (std::uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
    const Entity* ents = s->data();
    std::sort(idx.begin(), idx.end(), [ents](std::uint32_t a, std::uint32_t b) { return ents[a].index < ents[b].index; });
    h.u64(idx.size());
    for (std::uint32_t i : idx) {
      h.u64(ents[i].bits());
      detail::hash_value_into(h, s->at(i));
    }
  }

  std::vector<std::uint32_t, StorageAllocator<std::uint32_t>> generations_;
  std::vector<std::uint8_t, StorageAllocator<std::uint8_t>> live_;
  std::vector<std::uint32_t> free_;
  std::vector<std::unique_ptr<PoolBase>> pools_;  // indexed by TypeId; null when unused
  std::vector<PoolBase*> active_pools_;           // the non-null pools, creation order
  std::vector<std::unique_ptr<Group>> groups_;
  std::vector<std::shared_ptr<void>> resources_;  // indexed by TypeId
  mutable std::atomic<int> iterating_{0};

  mutable std::mutex hierarchy_mutex_;
  mutable std::vector<Entity> hierarchy_order_;
  mutable std::atomic<std::uint64_t> hierarchy_built_{~0ull};  // version the cache was built at
  std::uint64_t hierarchy_version_ = 0;
};

template <typename... Ts>
class View {
 public:
  using value_type = std::tuple<Entity, Ts&...>;
  class iterator {
   public:
    using value_type = View::value_type;
    using difference_type = std::ptrdiff_t;
    iterator() = default;
    value_type operator*() const {
      return value_type(ents_[i_], *std::get<Storage<std::remove_const_t<Ts>>*>(pools_)->try_get(ents_[i_])...);
    }
    iterator& operator++() {
      ++i_;
      skip();
      return *this;
    }
    iterator operator++(int) {
      iterator t = *this;
      ++*this;
      return t;
    }
    friend bool operator==(const iterator& a, const iterator& b) { return a.i_ == b.i_; }

   private:
    friend class View;
    using Pools = std::tuple<Storage<std::remove_const_t<Ts>>*...>;
    iterator(const Entity* ents, std::size_t i, std::size_t n, Pools pools)
        : ents_(ents), i_(i), n_(n), pools_(pools) {
      skip();
    }
    void skip() {
      while (i_ < n_ && !(std::get<Storage<std::remove_const_t<Ts>>*>(pools_)->contains(ents_[i_]) && ...)) ++i_;
    }
    const Entity* ents_ = nullptr;
    std::size_t i_ = 0, n_ = 0;
    Pools pools_{};
  };

  explicit View(World& w) : guard_(w) {
    auto d = w.driver<Ts...>();
    if (d.set) {
      ents_ = d.set->data();
      n_ = d.size;
      pools_ = typename iterator::Pools(w.find_storage<std::remove_const_t<Ts>>()...);
    }
  }
  iterator begin() const { return iterator(ents_, 0, n_, pools_); }
  iterator end() const { return iterator(ents_, n_, n_, pools_); }

 private:
  World::IterationGuard guard_;
  const Entity* ents_ = nullptr;
  std::size_t n_ = 0;
  typename iterator::Pools pools_{};
};

template <typename... Ts, typename... Us, typename F>
void World::each_range(Exclude<Us...>, F& f, std::size_t begin, std::size_t end) {
  static_assert(sizeof...(Ts) > 0, "a query needs at least one component type");
  IterationGuard guard(*this);
  const Driver d = driver<Ts...>();
  if (!d.set) return;
  end = std::min(end, d.size);
  if (begin >= end) return;
  auto pools = std::make_tuple(find_storage<std::remove_const_t<Ts>>()...);
  const auto excluded = std::array<const SparseSet*, sizeof...(Us) + 1>{
      static_cast<const SparseSet*>(find_storage<std::remove_const_t<Us>>())..., nullptr};
  auto is_excluded = [&excluded](Entity e) {
    for (const SparseSet* s : excluded)
      if (s && s->contains(e)) return true;
    return false;
  };
  const Entity* ents = d.set->data();
  constexpr bool wants_entity = std::is_invocable_v<F&, Entity, Ts&...>;
  static_assert(wants_entity || std::is_invocable_v<F&, Ts&...>,
                "query callback must take (Ts&...) or (Entity, Ts&...)");

  if (d.group) {
    // Packed prefix: every storage holds the same entity at position i.
    auto values = std::make_tuple(std::get<Storage<std::remove_const_t<Ts>>*>(pools)->values()...);
    for (std::size_t i = begin; i < end; ++i) {
      if constexpr (sizeof...(Us) > 0)
        if (is_excluded(ents[i])) continue;
      if constexpr (wants_entity)
        f(ents[i], static_cast<Ts&>(std::get<std::remove_const_t<Ts>*>(values)[i])...);
      else
        f(static_cast<Ts&>(std::get<std::remove_const_t<Ts>*>(values)[i])...);
    }
    return;
  }
  for (std::size_t i = begin; i < end; ++i) {
    const Entity e = ents[i];
    const std::array<std::uint32_t, sizeof...(Ts)> at{
        std::get<Storage<std::remove_const_t<Ts>>*>(pools)->index_of(e)...};
    bool all = true;
    for (std::uint32_t a : at) all = all && a != SparseSet::npos;
    if (!all) continue;
    if constexpr (sizeof...(Us) > 0)
      if (is_excluded(e)) continue;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      if constexpr (wants_entity)
        f(e, static_cast<Ts&>(std::get<I>(pools)->at(at[I]))...);
      else
        f(static_cast<Ts&>(std::get<I>(pools)->at(at[I]))...);
    }(std::index_sequence_for<Ts...>{});
  }
}

}  // namespace simhuman::ecs
