// Component storage: a sparse set of entities plus a packed array of values, one
// storage per component type. Values sit in the same order as the entities, so a
// query walks both arrays linearly.
//
// Pointer and reference validity: a reference returned by a storage stays valid
// until the next structural change of that storage (an add or remove of that
// component type, or a change that moves entities inside an owning group that
// includes this type). Reading and writing values is not a structural change.
#pragma once
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "ecs/sparse_set.hpp"
#include "ecs/type_id.hpp"

namespace simhuman::ecs {

class PoolBase;

/// An owning group: the entities that have every one of its types are kept packed
/// at the front ([0, size)) of each owned storage, in the same order, so a query
/// over exactly those types is a walk over plain arrays. A storage belongs to at
/// most one group.
struct Group {
  std::vector<PoolBase*> pools;  ///< the owned storages
  std::uint32_t size = 0;        ///< entities in the packed prefix
};

/// The type-erased part of a storage, used by the world for structural work that
/// does not know the component type (destroying an entity, group maintenance).
class PoolBase : public SparseSet {
 public:
  PoolBase(std::string_view name, TypeId id) : name_(name), id_(id) {}
  /// Removes e's component; e must be present.
  virtual void erase(Entity e) = 0;
  virtual void clear() = 0;
  /// Exchanges the entities (and values) at dense positions i and j.
  virtual void swap_at(std::uint32_t i, std::uint32_t j) = 0;

  std::string_view name() const { return name_; }
  TypeId id() const { return id_; }
  Group* group() const { return group_; }
  /// Incremented by every structural change; cheap change detection.
  std::uint64_t version() const { return version_; }

 protected:
  friend class World;
  // Group bookkeeping, called by the derived storage after inserting / before erasing.
  void enter_group(Entity e) {
    if (!group_) return;
    for (PoolBase* p : group_->pools)
      if (!p->contains(e)) return;
    if (index_of(e) < group_->size) return;
    for (PoolBase* p : group_->pools) p->swap_at(p->index_of(e), group_->size);
    ++group_->size;
  }
  void leave_group(Entity e) {
    if (!group_ || index_of(e) >= group_->size) return;
    --group_->size;
    for (PoolBase* p : group_->pools) p->swap_at(p->index_of(e), group_->size);
  }

  std::string_view name_;
  TypeId id_;
  Group* group_ = nullptr;
  std::uint64_t version_ = 0;
};

template <typename T>
class Storage final : public PoolBase {
  static_assert(std::is_move_constructible_v<T> && std::is_move_assignable_v<T>, "components must be movable");
  static_assert(!std::is_const_v<T> && !std::is_reference_v<T>);

 public:
  using value_type = T;
  Storage() : PoolBase(type_name<T>(), type_id<T>()) {}

  /// Adds a component to e (which must not have one) and returns it.
  template <typename... Args>
  T& emplace(Entity e, Args&&... args) {
    if constexpr (std::is_aggregate_v<T>)
      values_.push_back(T{std::forward<Args>(args)...});
    else
      values_.emplace_back(std::forward<Args>(args)...);
    push(e);
    ++version_;
    enter_group(e);
    return values_[index_of(e)];
  }

  void erase(Entity e) override {
    leave_group(e);
    const std::uint32_t i = index_of(e);
    if (i + 1 != values_.size()) values_[i] = std::move(values_.back());
    values_.pop_back();
    pop_swap(i);
    ++version_;
  }

  void clear() override {
    values_.clear();
    clear_entities();
    if (group_) group_->size = 0;
    ++version_;
  }

  void swap_at(std::uint32_t i, std::uint32_t j) override {
    if (i == j) return;
    std::swap(values_[i], values_[j]);
    swap_entities(i, j);
    ++version_;
  }

  void reserve(std::size_t n) {
    values_.reserve(n);
    reserve_entities(n);
  }

  T* try_get(Entity e) {
    const std::uint32_t i = index_of(e);
    return i == npos ? nullptr : &values_[i];
  }
  const T* try_get(Entity e) const {
    const std::uint32_t i = index_of(e);
    return i == npos ? nullptr : &values_[i];
  }
  /// Value at dense position i (0 <= i < size()).
  T& at(std::uint32_t i) { return values_[i]; }
  const T& at(std::uint32_t i) const { return values_[i]; }
  T* values() { return values_.data(); }
  const T* values() const { return values_.data(); }

 private:
  std::vector<T, StorageAllocator<T>> values_;
};

}  // namespace simhuman::ecs
