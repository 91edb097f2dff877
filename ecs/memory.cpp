// The block cache behind StorageAllocator (see memory.hpp).
#include "ecs/memory.hpp"

#include <map>
#include <mutex>
#include <vector>

namespace simhuman::ecs::memory {

namespace {
constexpr std::align_val_t kBlockAlign{64};

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCaching = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kCaching = false;
#else
constexpr bool kCaching = true;
#endif
#else
constexpr bool kCaching = true;
#endif

struct Cache {
  std::mutex mutex;
  std::map<std::size_t, std::vector<void*>> free;  // exact byte size -> blocks
  std::size_t bytes = 0;
  std::size_t limit = std::size_t{256} << 20;
  ~Cache() { drop(); }
  void drop() {
    for (auto& [size, blocks] : free)
      for (void* p : blocks) ::operator delete(p, kBlockAlign);
    free.clear();
    bytes = 0;
  }
};
Cache& cache() {
  static Cache c;
  return c;
}
}  // namespace

void* allocate_block(std::size_t bytes) {
  if (kCaching) {
    Cache& c = cache();
    std::lock_guard lock(c.mutex);
    auto it = c.free.find(bytes);
    if (it != c.free.end() && !it->second.empty()) {
      void* p = it->second.back();
      it->second.pop_back();
      c.bytes -= bytes;
      return p;
    }
  }
  return ::operator new(bytes, kBlockAlign);
}

void deallocate_block(void* p, std::size_t bytes) noexcept {
  if (kCaching) {
    Cache& c = cache();
    std::lock_guard lock(c.mutex);
    if (c.bytes + bytes <= c.limit) {
      try {
        c.free[bytes].push_back(p);
        c.bytes += bytes;
        return;
      } catch (...) {
        // No room to remember the block: give it back instead.
      }
    }
  }
  ::operator delete(p, kBlockAlign);
}

std::size_t cached_bytes() {
  std::lock_guard lock(cache().mutex);
  return cache().bytes;
}

void set_cache_limit(std::size_t bytes) {
  std::lock_guard lock(cache().mutex);
  cache().limit = bytes;
}

std::size_t cache_limit() {
  std::lock_guard lock(cache().mutex);
  return cache().limit;
}

void release_cached_blocks() {
  std::lock_guard lock(cache().mutex);
  cache().drop();
}

}  // namespace simhuman::ecs::memory
