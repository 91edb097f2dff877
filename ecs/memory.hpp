// Recycled large blocks for storages.
//
// Bulk creation is dominated by first-touch page faults on virtual machines: on the
// development VM one fresh 4 KiB page costs about 13.5 us (3.3 ns per byte), more
// than everything else creating an entity does. Storages therefore take their big
// arrays (16 KiB and up) from a process-wide cache of blocks that earlier storages
// gave back, so a world that is rebuilt, or entities that churn, reuse memory that
// is already mapped. The cache keeps at most `cache_limit()` bytes (256 MiB by
// default) and release_cached_blocks() returns everything to the system.
//
// Under AddressSanitizer the cache is bypassed so use-after-free stays detectable.
#pragma once
#include <cstddef>
#include <new>

namespace simhuman::ecs {

namespace memory {
/// Blocks at least this large are cached.
inline constexpr std::size_t kMinCachedBlock = std::size_t{16} * 1024;
void* allocate_block(std::size_t bytes);
void deallocate_block(void* p, std::size_t bytes) noexcept;
/// Bytes currently held in the cache (not in use by any storage).
std::size_t cached_bytes();
void set_cache_limit(std::size_t bytes);
std::size_t cache_limit();
/// Frees every cached block.
void release_cached_blocks();
}  // namespace memory

/// std::allocator replacement used by storages: big arrays come from the block cache.
template <typename T>
struct StorageAllocator {
  using value_type = T;
  StorageAllocator() = default;
  template <typename U>
  StorageAllocator(const StorageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= memory::kMinCachedBlock) return static_cast<T*>(memory::allocate_block(bytes));
    return static_cast<T*>(::operator new (bytes, std::align_val_t{alignof(T) > 16 ? alignof(T) : 16}));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= memory::kMinCachedBlock) return memory::deallocate_block(p, bytes);
    ::operator delete (p, std::align_val_t{alignof(T) > 16 ? alignof(T) : 16});
  }
  template <typename U>
  friend bool operator==(const StorageAllocator&, const StorageAllocator<U>&) noexcept {
    return true;
  }
};

}  // namespace simhuman::ecs
