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
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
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

// Query terms. A query lists terms; each is one of
//   T, const T     the entity must have a T; the callback gets T& (a write) or const T& (a read)
//   With<T>        the entity must have a T; no access, nothing passed (a filter)
//   Without<T>     the entity must not have a T; no access, nothing passed
//   Opt<T>         an optional T: the callback gets T* (Opt<const T>: const T*), null when absent
// At least one term must be required (T, const T or With<T>): the smallest of
// their storages drives the walk.
//
//   w.each<const Person, Opt<const Walker>, Without<Agent>>(
//       [](Entity e, const Person& p, const Walker* walker) { ... });
template <typename T>
struct With {};
template <typename T>
struct Without {};
template <typename T>
struct Opt {};

namespace detail {
/// How a query term behaves; see the list above.
template <typename T>
struct Term {
  using Component = std::remove_const_t<T>;
  static constexpr bool required = true, data = true, optional = false, excluded = false;
  static constexpr bool write = !std::is_const_v<T>;
};
template <typename T>
struct Term<With<T>> {
  using Component = std::remove_const_t<T>;
  static constexpr bool required = true, data = false, optional = false, excluded = false, write = false;
};
template <typename T>
struct Term<Without<T>> {
  using Component = std::remove_const_t<T>;
  static constexpr bool required = false, data = false, optional = false, excluded = true, write = false;
};
template <typename T>
struct Term<Opt<T>> {
  using Component = std::remove_const_t<T>;
  static constexpr bool required = false, data = true, optional = true, excluded = false;
  static constexpr bool write = !std::is_const_v<T>;
};
/// True when every term is a plain component (T or const T): the fast path.
template <typename... Ts>
inline constexpr bool plain_terms_v = ((Term<Ts>::required && Term<Ts>::data) && ...);
/// True when no term writes (a query a const World can run).
template <typename... Ts>
inline constexpr bool read_only_terms_v = (!Term<Ts>::write && ...);
template <typename... Ts>
inline constexpr bool has_required_term_v = (Term<Ts>::required || ...);
}  // namespace detail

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
                    !std::is_same_v<std::remove_cvref_t<Ts>, Children>)&&...),
                  "use World::set_parent to build hierarchies");
    const Entity e = create();
    // A new entity has no components yet: emplace without the checks add() makes.
    (storage<std::remove_cvref_t<Ts>>().emplace(e, std::forward<Ts>(components)), ...);
    if (!add_hooks_.empty()) (run_hooks(add_hooks_, type_id<std::remove_cvref_t<Ts>>(), e), ...);
    return e;
  }
  /// Destroys e, its components and every descendant in the hierarchy (a person's
  /// joints go with the person: nothing is left behind that still acts). To keep
  /// children, detach them first (set_parent(child, null_entity)). Throws on a
  /// stale handle.
  void destroy(Entity e);
  /// The same as destroy (kept for callers that say so explicitly).
  void destroy_recursive(Entity e) { destroy(e); }
  bool alive(Entity e) const {
    return e.index < generations_.size() && generations_[e.index] == e.generation && live_[e.index];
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
    T& added = s.emplace(e, std::forward<Args>(args)...);
    if (add_hooks_.empty()) return added;
    run_hooks(add_hooks_, type_id<T>(), e);
    if (T* p = s.try_get(e)) return *p;  // a hook may have moved it (or taken it away again)
    throw Error("an on_add hook removed the " + std::string(type_name<T>()) + " just added to " + describe(e));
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
    run_hooks(remove_hooks_, type_id<T>(), e);  // the component is still there for the hook to read
    if (s->contains(e)) s->erase(e);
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
  /// Calls f for every entity that matches the query terms Ts (see the list at the
  /// top: T, const T, With<T>, Without<T>, Opt<T>), as f(data...) or f(Entity,
  /// data...), where data are the T& / const T& / T* of the data terms in order.
  /// A const T gives f a const reference (a read; the scheduler uses this).
  ///
  /// Order: if an owning group covers exactly the required types, group order;
  /// otherwise the dense order of the smallest required storage, which is insertion
  /// order except that a removal moves that storage's last entity into the hole.
  /// The same sequence of operations always gives the same order.
  template <typename... Ts, typename F>
  void each(F&& f) {
    each_range<Ts...>(Exclude<>{}, f, 0, SIZE_MAX);
  }
  template <typename... Ts, typename... Us, typename F>
  void each(Exclude<Us...> ex, F&& f) {
    each_range<Ts...>(ex, f, 0, SIZE_MAX);
  }
  /// A query on a const World: every term must be a read (const T, Opt<const T>) or a filter.
  template <typename... Ts, typename F>
  void each(F&& f) const {
    static_assert(detail::read_only_terms_v<Ts...>, "a query on a const World only reads: use const T");
    const_cast<World*>(this)->each_range<Ts...>(Exclude<>{}, f, 0, SIZE_MAX);
  }

  /// The range-for form of each: `for (auto [e, p, v] : w.view<Position, const Velocity>())`.
  /// Convenient, but every step looks each component up; each() is the fast path.
  /// Structural changes are refused while the view object (or a copy of it) is alive.
  template <typename... Ts>
  View<Ts...> view() {
    return View<Ts...>(*this);
  }
  template <typename... Ts>
  View<Ts...> view() const {
    static_assert((std::is_const_v<Ts> && ...), "a view of a const World only reads: use const T");
    return View<Ts...>(const_cast<World&>(*this));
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
  std::size_t count(Exclude<Us...> ex = {}) const {
    std::size_t n = 0;
    if constexpr (detail::plain_terms_v<Ts...>) {
      auto counter = [&n](Entity, const std::remove_const_t<Ts>&...) { ++n; };
      const_cast<World*>(this)->each_range<const std::remove_const_t<Ts>...>(ex, counter, 0, SIZE_MAX);
    } else {
      auto counter = [&n](Entity, auto&&...) { ++n; };
      const_cast<World*>(this)->each_range<Ts...>(ex, counter, 0, SIZE_MAX);
    }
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

  // ---- hooks ----------------------------------------------------------------
  /// Called with the world and the entity right after a T is added to it (create,
  /// add, set on a missing component, a command buffer's add), and right before a T
  /// is removed from it (remove, destroy, clear), while the T can still be read.
  /// Hooks run at structural changes, never during a query, so they may make
  /// structural changes themselves (destroy a person's joints, add a companion
  /// component). Hooks of one type run in the order they were added.
  using Hook = std::function<void(World&, Entity)>;
  // on_add and on_remove move the hook into the table; clang-tidy 14 takes the move
  // inside the template's dependent call for a const use (a false positive).
  template <typename T>
  void on_add(Hook hook) {  // NOLINT(performance-unnecessary-value-param): moved, see above
    add_hook(add_hooks_, type_id<T>(), std::move(hook));
  }
  template <typename T>
  void on_remove(Hook hook) {  // NOLINT(performance-unnecessary-value-param): as on_add
    add_hook(remove_hooks_, type_id<T>(), std::move(hook));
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
  // Counts live iterations (queries and View objects). A copy counts as one more,
  // so copying a View and destroying both leaves the count where it was.
  struct IterationGuard {
    explicit IterationGuard(const World& w) : w_(w) { w_.iterating_.fetch_add(1, std::memory_order_relaxed); }
    IterationGuard(const IterationGuard& o) : w_(o.w_) { w_.iterating_.fetch_add(1, std::memory_order_relaxed); }
    IterationGuard& operator=(const IterationGuard&) = delete;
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
    if (!alive(e)) throw Error("cannot change " + std::string(what) + " of " + describe(e));
  }
  [[noreturn]] void throw_missing(Entity e, std::string_view what) const;
  static void add_hook(std::vector<std::vector<Hook>>& table, TypeId id, Hook hook);
  void run_hooks(const std::vector<std::vector<Hook>>& table, TypeId id, Entity e);
  Group& make_group(std::vector<PoolBase*> pools);
  void detach(Entity child);
  void destroy_one(Entity e);

  // The storages of the required terms of a query (T, const T, With<T>), in order.
  template <typename... Ts>
  auto required_pools() const {
    constexpr std::size_t n = ((detail::Term<Ts>::required ? 1 : 0) + ... + 0);
    std::array<const PoolBase*, n> pools{};
    std::size_t k = 0;
    ((detail::Term<Ts>::required
          ? void(pools[k++] = static_cast<const PoolBase*>(find_storage<typename detail::Term<Ts>::Component>()))
          : void()),
     ...);
    return pools;
  }

  template <typename... Ts>
  Driver driver() const {
    static_assert(detail::has_required_term_v<Ts...>,
                  "a query needs at least one required term (T, const T or With<T>)");
    const auto pools = required_pools<Ts...>();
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

  // The general query walk (any terms); each_range's plain path is the fast one.
  template <typename... Ts, typename F>
  void each_terms(F& f, std::size_t begin, std::size_t end);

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
    std::sort(idx.begin(), idx.end(),
              [ents](std::uint32_t a, std::uint32_t b) { return ents[a].index < ents[b].index; });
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
  std::vector<std::shared_ptr<void>> resources_;             // indexed by TypeId
  std::vector<std::vector<Hook>> add_hooks_, remove_hooks_;  // indexed by TypeId; empty until a hook is added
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
    iterator(const Entity* ents, std::size_t i, std::size_t n, Pools pools) : ents_(ents), i_(i), n_(n), pools_(pools) {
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

template <typename... Ts, typename F>
void World::each_terms(F& f, std::size_t begin, std::size_t end) {
  using detail::Term;
  IterationGuard guard(*this);
  const Driver d = driver<Ts...>();
  if (!d.set) return;
  end = std::min(end, d.size);
  if (begin >= end) return;
  constexpr std::size_t n = sizeof...(Ts);
  const std::tuple<Storage<typename Term<Ts>::Component>*...> pools{find_storage<typename Term<Ts>::Component>()...};
  const Entity* ents = d.set->data();
  // The argument a term gives the callback: a reference, a pointer, or nothing.
  auto arg = [&]<std::size_t I>(std::integral_constant<std::size_t, I>, Entity e, std::uint32_t at) {
    using T = std::tuple_element_t<I, std::tuple<Ts...>>;
    using C = typename Term<T>::Component;
    using Ref = std::conditional_t<Term<T>::write, C, const C>;
    auto* pool = std::get<I>(pools);
    if constexpr (!Term<T>::data) {
      return std::tuple<>{};
    } else if constexpr (Term<T>::optional) {
      return std::tuple<Ref*>{pool ? static_cast<Ref*>(pool->try_get(e)) : nullptr};
    } else {
      return std::tuple<Ref&>{pool->at(at)};
    }
  };
  for (std::size_t i = begin; i < end; ++i) {
    const Entity e = ents[i];
    std::array<std::uint32_t, n> at{};
    bool match = true;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((match = match &&
                [&] {
                  using T = std::tuple_element_t<I, std::tuple<Ts...>>;
                  auto* pool = std::get<I>(pools);
                  if constexpr (Term<T>::excluded) {
                    return !pool || !pool->contains(e);
                  } else if constexpr (Term<T>::required) {
                    // In an exact group every required storage holds e at position i.
                    at[I] = d.group ? static_cast<std::uint32_t>(i) : pool->index_of(e);
                    return at[I] != SparseSet::npos;
                  } else {
                    return true;
                  }
                }()),
       ...);
    }
    (std::index_sequence_for<Ts...>{});
    if (!match) continue;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      std::apply(
          [&](auto&&... a) {
            if constexpr (std::is_invocable_v<F&, Entity, decltype(a)...>)
              f(e, std::forward<decltype(a)>(a)...);
            else
              f(std::forward<decltype(a)>(a)...);
          },
          std::tuple_cat(arg(std::integral_constant<std::size_t, I>{}, e, at[I])...));
    }
    (std::index_sequence_for<Ts...>{});
  }
}

template <typename... Ts, typename... Us, typename F>
void World::each_range(Exclude<Us...>, F& f, std::size_t begin, std::size_t end) {
  static_assert(sizeof...(Ts) > 0, "a query needs at least one component type");
  if constexpr (!detail::plain_terms_v<Ts...>) {
    each_terms<Ts..., Without<Us>...>(f, begin, end);
    return;
  } else {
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
      }
      (std::index_sequence_for<Ts...>{});
    }
  }
}

}  // namespace simhuman::ecs
