// What a system may ask for. A system is a plain function whose parameters declare
// its access, so the scheduler knows what it reads and writes without being told:
//
//   void integrate(Query<Position, const Velocity> q, Res<const Time> t) {
//     q.each([&](Position& p, const Velocity& v) { p.x += v.x * float(t->dt); ... });
//   }
//
//   Query<Ts...>   components: `const T` is a read, `T` a write
//   Res<T>         a resource: `Res<const T>` reads, `Res<T>` writes
//   Commands       the system's own CommandBuffer (applied at the end of the stage)
//   World&         exclusive access: the system runs alone
//   SystemContext& everything, with access declared by hand on the builder
//                  (.reads<...>() / .writes<...>()) and checked at run time
#pragma once
#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include "ecs/command_buffer.hpp"
#include "ecs/thread_pool.hpp"
#include "ecs/type_id.hpp"
#include "ecs/world.hpp"

namespace simhuman::ecs {

/// One declared access: a component or resource type, read or written.
struct AccessItem {
  enum class Kind : unsigned char { Component, Resource };
  Kind kind;
  TypeId id;
  bool write;
  std::string name;
};

/// The declared access of a system.
struct Access {
  std::vector<AccessItem> items;
  bool exclusive = false;  ///< takes World&: conflicts with every other system

  template <typename T>
  void component(bool write) { add(AccessItem::Kind::Component, type_id<T>(), write, type_name<T>()); }
  template <typename T>
  void resource(bool write) { add(AccessItem::Kind::Resource, type_id<T>(), write, type_name<T>()); }
  void add(AccessItem::Kind k, TypeId id, bool write, std::string_view name);
  /// True if this access allows reading (write=false) or writing the item.
  bool allows(AccessItem::Kind k, TypeId id, bool write) const;
  /// Names of the items on which a and b conflict (empty if they can run together).
  static std::vector<std::string> conflicts(const Access& a, const Access& b);
};

template <typename... Ts>
class Query;

/// Per-call context handed to systems (directly, or behind their typed parameters).
class SystemContext {
 public:
  SystemContext(World& w, CommandBuffer& c, ThreadPool& p, const Access& a, std::string_view name)
      : world_(w), commands_(c), pool_(p), access_(a), name_(name) {}
  World& world() { return world_; }
  CommandBuffer& commands() { return commands_; }
  ThreadPool& pool() { return pool_; }
  std::string_view name() const { return name_; }
  const Access& access() const { return access_; }
  /// Throws unless the system declared this access (or is exclusive).
  void require(AccessItem::Kind k, TypeId id, bool write, std::string_view type) const;
  /// A query over Ts, checked against the declared access.
  template <typename... Ts>
  Query<Ts...> query();
  /// A resource, checked against the declared access (const T for a read).
  template <typename T>
  T& resource();

 private:
  World& world_;
  CommandBuffer& commands_;
  ThreadPool& pool_;
  const Access& access_;
  std::string_view name_;
};

/// A query handle: iteration over the entities that have all of Ts.
template <typename... Ts>
class Query {
 public:
  Query(World& w, ThreadPool* pool) : world_(&w), pool_(pool) {}

  /// f(Ts&...) or f(Entity, Ts&...), in the order World::each documents.
  template <typename F>
  void each(F&& f) const { world_->each<Ts...>(std::forward<F>(f)); }
  template <typename... Us, typename F>
  void each(Exclude<Us...> ex, F&& f) const { world_->each<Ts...>(ex, std::forward<F>(f)); }

  /// Like each, but split into chunks of `grain` driver positions over the thread
  /// pool. f runs concurrently on different entities: it may write the components
  /// it is given, nothing shared.
  template <typename F>
  void par_each(F&& f, std::size_t grain = 4096) const { par_each(Exclude<>{}, std::forward<F>(f), grain); }
  template <typename... Us, typename F>
  void par_each(Exclude<Us...> ex, F&& f, std::size_t grain = 4096) const {
    const std::size_t n = world_->query_extent<Ts...>();
    auto run = [&](std::size_t b, std::size_t e) { world_->each_range<Ts...>(ex, f, b, e); };
    if (!pool_) {
      run(0, n);
      return;
    }
    pool_->parallel_for(n, grain, run);
  }

  /// Random access to a component type the query declares (e.g. a parent's).
  template <typename T>
  auto* try_get(Entity e) const {
    static_assert(contains_v<T>, "Query::try_get: T must be one of the query's types (with its constness)");
    return world_->try_get<T>(e);
  }
  template <typename T>
  auto& get(Entity e) const {
    static_assert(contains_v<T>, "Query::get: T must be one of the query's types (with its constness)");
    return world_->get<T>(e);
  }
  std::size_t count() const { return world_->count<Ts...>(); }
  /// Read-only view of the world's hierarchy (structure never changes mid-stage).
  const World& world() const { return *world_; }

  static void declare(Access& a) { (a.component<std::remove_const_t<Ts>>(!std::is_const_v<Ts>), ...); }

 private:
  template <typename T>
  static constexpr bool contains_v =
      (std::is_same_v<T, Ts> || ...) || (std::is_const_v<T> && (std::is_same_v<std::remove_const_t<T>, Ts> || ...));
  World* world_;
  ThreadPool* pool_;
};

/// A resource handle: Res<const T> reads, Res<T> writes.
template <typename T>
class Res {
 public:
  explicit Res(T& r) : r_(&r) {}
  T& operator*() const { return *r_; }
  T* operator->() const { return r_; }
  static void declare(Access& a) { a.resource<std::remove_const_t<T>>(!std::is_const_v<T>); }

 private:
  T* r_;
};

/// The system's command buffer.
class Commands {
 public:
  explicit Commands(CommandBuffer& c) : c_(&c) {}
  CommandBuffer& operator*() const { return *c_; }
  CommandBuffer* operator->() const { return c_; }
  static void declare(Access&) {}

 private:
  CommandBuffer* c_;
};

template <typename... Ts>
Query<Ts...> SystemContext::query() {
  (require(AccessItem::Kind::Component, type_id<Ts>(), !std::is_const_v<Ts>, type_name<Ts>()), ...);
  return Query<Ts...>(world_, &pool_);
}
template <typename T>
T& SystemContext::resource() {
  require(AccessItem::Kind::Resource, type_id<T>(), !std::is_const_v<T>, type_name<T>());
  return world_.resource<std::remove_const_t<T>>();
}

namespace detail {
template <typename P>
struct Param;
template <typename... Ts>
struct Param<Query<Ts...>> {
  static void declare(Access& a) { Query<Ts...>::declare(a); }
  static Query<Ts...> fetch(SystemContext& c) { return Query<Ts...>(c.world(), &c.pool()); }
};
template <typename T>
struct Param<Res<T>> {
  static void declare(Access& a) { Res<T>::declare(a); }
  static Res<T> fetch(SystemContext& c) { return Res<T>(c.world().template resource<std::remove_const_t<T>>()); }
};
template <>
struct Param<Commands> {
  static void declare(Access&) {}
  static Commands fetch(SystemContext& c) { return Commands(c.commands()); }
};
template <>
struct Param<World&> {
  static void declare(Access& a) { a.exclusive = true; }
  static World& fetch(SystemContext& c) { return c.world(); }
};
template <>
struct Param<SystemContext&> {
  static void declare(Access&) {}
  static SystemContext& fetch(SystemContext& c) { return c; }
};

template <typename F>
struct Signature : Signature<decltype(&std::remove_cvref_t<F>::operator())> {};
template <typename R, typename... A>
struct Signature<R (*)(A...)> {
  using Args = std::tuple<A...>;
};
template <typename R, typename... A>
struct Signature<R(A...)> {
  using Args = std::tuple<A...>;
};
template <typename C, typename R, typename... A>
struct Signature<R (C::*)(A...) const> {
  using Args = std::tuple<A...>;
};
template <typename C, typename R, typename... A>
struct Signature<R (C::*)(A...)> {
  using Args = std::tuple<A...>;
};

template <typename A>
using ParamOf = Param<std::conditional_t<std::is_lvalue_reference_v<A>, A, std::remove_cvref_t<A>>>;

template <typename F, typename... A>
void declare_params(Access& a, std::tuple<A...>*) {
  (ParamOf<A>::declare(a), ...);
}
template <typename F, typename... A>
void invoke_params(F& f, SystemContext& c, std::tuple<A...>*) {
  f(ParamOf<A>::fetch(c)...);
}
}  // namespace detail

}  // namespace simhuman::ecs
