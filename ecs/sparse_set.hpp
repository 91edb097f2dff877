// The sparse set: maps entities to positions in a packed (dense) array in O(1).
// Every component storage is one of these plus a parallel array of values, so
// iteration walks contiguous memory and add/remove/has are a few loads.
//
// The sparse side is paged (4096 slots a page) so a world with a few entities at
// high indices does not pay for a huge array. The dense side stores whole handles,
// so a lookup with a stale handle (old generation) misses instead of aliasing the
// entity that reuses the slot.
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "ecs/entity.hpp"
#include "ecs/memory.hpp"

namespace simhuman::ecs {

class SparseSet {
 public:
  static constexpr std::uint32_t npos = 0xFFFFFFFFu;
  static constexpr std::uint32_t kPageBits = 12;
  static constexpr std::uint32_t kPageSize = 1u << kPageBits;

  SparseSet() = default;
  SparseSet(SparseSet&&) noexcept = default;
  SparseSet& operator=(SparseSet&&) noexcept = default;
  virtual ~SparseSet() = default;

  /// Position of e in the dense array, or npos when e (this exact generation) is absent.
  std::uint32_t index_of(Entity e) const {
    const std::uint32_t page = e.index >> kPageBits;
    if (page >= pages_.size() || !pages_[page]) return npos;
    const std::uint32_t i = pages_[page][e.index & (kPageSize - 1)];
    return (i != npos && dense_[i] == e) ? i : npos;
  }
  bool contains(Entity e) const { return index_of(e) != npos; }
  std::size_t size() const { return dense_.size(); }
  bool empty() const { return dense_.empty(); }
  /// The packed entities, in iteration order.
  std::span<const Entity> entities() const { return dense_; }
  const Entity* data() const { return dense_.data(); }

 protected:
  // Appends e (which must be absent) and returns its dense position.
  std::uint32_t push(Entity e) {
    const auto i = static_cast<std::uint32_t>(dense_.size());
    dense_.push_back(e);
    slot(e.index) = i;
    return i;
  }
  // Swap-removes the element at dense position i; the last element moves into i.
  void pop_swap(std::uint32_t i) {
    const Entity gone = dense_[i];
    const Entity last = dense_.back();
    dense_[i] = last;
    slot(last.index) = i;
    slot(gone.index) = npos;
    dense_.pop_back();
  }
  // Exchanges dense positions i and j (used by owning groups and sorting).
  void swap_entities(std::uint32_t i, std::uint32_t j) {
    std::swap(dense_[i], dense_[j]);
    slot(dense_[i].index) = i;
    slot(dense_[j].index) = j;
  }
  void clear_entities() {
    dense_.clear();
    pages_.clear();
  }
  void reserve_entities(std::size_t n) { dense_.reserve(n); }

 private:
  std::uint32_t& slot(std::uint32_t index) {
    const std::uint32_t page = index >> kPageBits;
    if (page >= pages_.size()) pages_.resize(page + 1);
    if (!pages_[page]) {
      pages_[page].reset(StorageAllocator<std::uint32_t>{}.allocate(kPageSize));
      std::fill_n(pages_[page].get(), kPageSize, npos);
    }
    return pages_[page][index & (kPageSize - 1)];
  }

  struct PageDeleter {
    void operator()(std::uint32_t* p) const noexcept { StorageAllocator<std::uint32_t>{}.deallocate(p, kPageSize); }
  };
  std::vector<Entity, StorageAllocator<Entity>> dense_;
  std::vector<std::unique_ptr<std::uint32_t[], PageDeleter>> pages_;
};

}  // namespace simhuman::ecs
