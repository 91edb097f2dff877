// What a system may ask for. A system is a plain function whose parameters declare
// its access, so the scheduler knows what it reads and writes without being told:
//
//   void integrate(Query<Position, const Velocity> q, Res<const Time> t) {
//     q.each([&](Position& p, const Velocity& v) { p.x += v.x * float(t->dt); ... });
//   }
//
//   Query<Terms...>  components (terms in world.hpp): `const T` is a read, `T` a write,
//                    With<T> / Without<T> filter without access, Opt<T> is optional
//   Res<T>           a resource: `Res<const T>` reads, `Res<T>` writes (it must exist)
//   OptRes<T>        the same, or null when the world has none
//   Local<T>         state of this system's own, kept between runs (starts as T{})
//   EventWriter<E>   sends events of type E (see event.hpp)
//   EventReader<E>   reads the events of type E sent since this system last ran
//   Commands         the system's own CommandBuffer (applied at the end of the stage)
//   const World&     reads anything (a renderer, a recorder): conflicts with every writer
//   World&           exclusive access: the system runs alone
//   SystemContext&   everything, with access declared by hand on the builder
//                    (.reads<...>() / .writes<...>()) and checked at run time
#pragma once
#include <algorithm>
#include <cstddef>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "ecs/command_buffer.hpp"
#include "ecs/event.hpp"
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
  bool exclusive = false;    ///< takes World&: conflicts with every other system
  bool reads_world = false;  ///< takes const World&: reads everything, conflicts with every writer

  template <typename T>
  void component(bool write) {
    add(AccessItem::Kind::Component, type_id<T>(), write, type_name<T>());
  }
  template <typename T>
  void resource(bool write) {
    add(AccessItem::Kind::Resource, type_id<T>(), write, type_name<T>());
  }
  void add(AccessItem::Kind k, TypeId id, bool write, std::string_view name);
  /// True if this access allows reading (write=false) or writing the item.
  bool allows(AccessItem::Kind k, TypeId id, bool write) const;
  /// Names of the items on which a and b conflict (empty if they can run together).
  static std::vector<std::string> conflicts(const Access& a, const Access& b);
  /// Adds every item (and flag) of o.
  void merge(const Access& o);
  /// True when nothing is written (a run condition's access must be).
  bool read_only() const;
};

/// A system's own state between runs (Local<T> parameters, event cursors).
class Locals {
 public:
  template <typename T>
  T& get() {
    const TypeId id = type_id<T>();
    for (auto& [k, v] : slots_)
      if (k == id) return *static_cast<T*>(v.get());
    slots_.emplace_back(id, std::make_shared<T>());
    return *static_cast<T*>(slots_.back().second.get());
  }
  void clear() { slots_.clear(); }

 private:
  std::vector<std::pair<TypeId, std::shared_ptr<void>>> slots_;
};

template <typename... Ts>
class Query;

/// Per-call context handed to systems (directly, or behind their typed parameters).
class SystemContext {
 public:
  SystemContext(World& w, CommandBuffer& c, ThreadPool& p, const Access& a, std::string_view name,
                Locals* locals = nullptr)
      : world_(w), commands_(c), pool_(p), access_(a), name_(name), locals_(locals) {}
  World& world() { return world_; }
  CommandBuffer& commands() { return commands_; }
  ThreadPool& pool() { return pool_; }
  /// The system's own state of type T (Local<T>); throws outside a scheduled system.
  template <typename T>
  T& local() {
    if (!locals_) throw Error("system '" + std::string(name_) + "' has no local state here");
    return locals_->get<T>();
  }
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
  Locals* locals_;
};

/// A query handle: iteration over the entities that match the terms Ts (see
/// world.hpp: T, const T, With<T>, Without<T>, Opt<T>). A system gets one through
/// its parameters; tools make one over a world (a const World for read-only terms).
template <typename... Ts>
class Query {
 public:
  Query(World& w, ThreadPool* pool) : world_(&w), pool_(pool) {}
  /// A read-only query over a const world (every term a read or a filter).
  explicit Query(const World& w, ThreadPool* pool = nullptr) : world_(const_cast<World*>(&w)), pool_(pool) {
    static_assert(detail::read_only_terms_v<Ts...>, "a query on a const World only reads: use const T");
  }

  /// f(data...) or f(Entity, data...), in the order World::each documents.
  template <typename F>
  void each(F&& f) const {
    world_->each<Ts...>(std::forward<F>(f));
  }
  template <typename... Us, typename F>
  void each(Exclude<Us...> ex, F&& f) const {
    world_->each<Ts...>(ex, std::forward<F>(f));
  }

  /// Like each, but split into chunks of `grain` driver positions over the thread
  /// pool. f runs concurrently on different entities: it may write the components
  /// it is given, nothing shared.
  template <typename F>
  void par_each(F&& f, std::size_t grain = 4096) const {
    par_each(Exclude<>{}, std::forward<F>(f), grain);
  }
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

  /// Random access to a component type the query reads or writes (e.g. a parent's):
  /// T as declared (T or const T; const T for a written one reads it).
  template <typename T>
  auto* try_get(Entity e) const {
    static_assert(allows_v<T>, "Query::try_get: T must be one of the query's data terms (with its constness)");
    return world_->try_get<T>(e);
  }
  template <typename T>
  auto& get(Entity e) const {
    static_assert(allows_v<T>, "Query::get: T must be one of the query's data terms (with its constness)");
    return world_->get<T>(e);
  }
  template <typename T>
  bool has(Entity e) const {
    static_assert(allows_v<const T>, "Query::has: T must be one of the query's data terms");
    return world_->has<T>(e);
  }
  bool alive(Entity e) const { return world_->alive(e); }
  /// The raw storage of a component type the query declares, for kernels that walk
  /// it directly (the skeleton system): Storage<T>* for a written T, const
  /// Storage<T>* for `const T`; null when no entity ever had a T.
  template <typename T>
  auto* storage() const {
    static_assert(allows_v<T>, "Query::storage: T must be one of the query's data terms (with its constness)");
    using S = Storage<std::remove_const_t<T>>;
    S* s = world_->find_storage<std::remove_const_t<T>>();
    if constexpr (std::is_const_v<T>)
      return static_cast<const S*>(s);
    else
      return s;
  }
  std::size_t count() const { return world_->count<Ts...>(); }
  /// The scheduler's thread pool (null outside a scheduler, or for a const world's
  /// query), for a system that splits its own work into independent parts.
  ThreadPool* pool() const { return pool_; }
  /// Formats a handle (for error messages).
  std::string describe(Entity e) const { return world_->describe(e); }

  static void declare(Access& a) {
    ((detail::Term<Ts>::data ? a.component<typename detail::Term<Ts>::Component>(detail::Term<Ts>::write) : void()),
     ...);
  }

 private:
  // T (written) or const T (read) is allowed when a data term gives that access.
  template <typename T>
  static constexpr bool allows_v = ((detail::Term<Ts>::data &&
                                     std::is_same_v<std::remove_const_t<T>, typename detail::Term<Ts>::Component> &&
                                     (std::is_const_v<T> || detail::Term<Ts>::write)) ||
                                    ...);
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

/// An optional resource: null when the world has none.
template <typename T>
class OptRes {
 public:
  explicit OptRes(T* r) : r_(r) {}
  explicit operator bool() const { return r_ != nullptr; }
  T* get() const { return r_; }
  T& operator*() const { return *r_; }
  T* operator->() const { return r_; }
  static void declare(Access& a) { a.resource<std::remove_const_t<T>>(!std::is_const_v<T>); }

 private:
  T* r_;
};

/// State of this system's own, kept between runs; starts value-initialised.
template <typename T>
class Local {
 public:
  explicit Local(T& v) : v_(&v) {}
  T& operator*() const { return *v_; }
  T* operator->() const { return v_; }

 private:
  T* v_;
};

/// Sends events of type E (the Events<E> resource must be registered: add_event).
template <typename E>
class EventWriter {
 public:
  explicit EventWriter(Events<E>& q) : q_(&q) {}
  void send(E e) const { q_->send(std::move(e)); }
  static void declare(Access& a) { a.resource<Events<E>>(true); }

 private:
  Events<E>* q_;
};

/// Reads the events of type E this system has not read yet, oldest first.
template <typename E>
class EventReader {
 public:
  EventReader(const Events<E>& q, EventCursor<E>& c) : q_(&q), c_(&c) {}
  template <typename F>
  void each(F&& f) const {
    c_->each(*q_, std::forward<F>(f));
  }
  std::vector<E> read() const { return c_->read(*q_); }
  std::size_t unread() const { return c_->unread(*q_); }
  bool empty() const { return unread() == 0; }
  static void declare(Access& a) { a.resource<Events<E>>(false); }

 private:
  const Events<E>* q_;
  EventCursor<E>* c_;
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
// Local<T>'s slot, so that a Local<EventCursor<E>> cannot alias a reader's cursor.
template <typename T>
struct LocalSlot {
  T value{};
};
template <typename E>
Events<E>& events_of(SystemContext& c) {
  Events<E>* q = c.world().template try_resource<Events<E>>();
  if (!q)
    throw Error("system '" + std::string(c.name()) + "' uses events of type " + std::string(type_name<E>()) +
                ", which are not registered (Scheduler::add_event)");
  return *q;
}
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
template <typename T>
struct Param<OptRes<T>> {
  static void declare(Access& a) { OptRes<T>::declare(a); }
  static OptRes<T> fetch(SystemContext& c) {
    return OptRes<T>(c.world().template try_resource<std::remove_const_t<T>>());
  }
};
template <typename T>
struct Param<Local<T>> {
  static void declare(Access&) {}
  static Local<T> fetch(SystemContext& c) { return Local<T>(c.template local<LocalSlot<T>>().value); }
};
template <typename E>
struct Param<EventWriter<E>> {
  static void declare(Access& a) { EventWriter<E>::declare(a); }
  static EventWriter<E> fetch(SystemContext& c) { return EventWriter<E>(events_of<E>(c)); }
};
template <typename E>
struct Param<EventReader<E>> {
  static void declare(Access& a) { EventReader<E>::declare(a); }
  static EventReader<E> fetch(SystemContext& c) {
    return EventReader<E>(events_of<E>(c), c.template local<EventCursor<E>>());
  }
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
struct Param<const World&> {
  static void declare(Access& a) { a.reads_world = true; }
  static const World& fetch(SystemContext& c) { return c.world(); }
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
auto invoke_params(F& f, SystemContext& c, std::tuple<A...>*) {
  return f(ParamOf<A>::fetch(c)...);
}
}  // namespace detail

}  // namespace simhuman::ecs
