// Tests for ecs/memory.hpp: the block cache recycles big storage arrays and
// respects its limit.
#include "ecs/memory.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace simhuman::ecs;

TEST(Memory, StorageAllocatorRoundTripsSmallAndLargeArrays) {
  StorageAllocator<double> alloc;
  double* small = alloc.allocate(10);
  double* large = alloc.allocate(100000);
  for (int i = 0; i < 10; ++i) small[i] = i;
  for (int i = 0; i < 100000; ++i) large[i] = i;
  EXPECT_EQ(small[9] + large[99999], 9 + 99999);
  alloc.deallocate(small, 10);
  alloc.deallocate(large, 100000);
  std::vector<int, StorageAllocator<int>> v(200000, 7);
  EXPECT_EQ(v.back(), 7);
}

#if !defined(__SANITIZE_ADDRESS__)
TEST(Memory, FreedBlocksAreReusedAndLimitIsHonoured) {
  memory::release_cached_blocks();
  EXPECT_EQ(memory::cached_bytes(), 0u);
  const std::size_t bytes = 1 << 20;
  void* p = memory::allocate_block(bytes);
  memory::deallocate_block(p, bytes);
  EXPECT_EQ(memory::cached_bytes(), bytes);
  void* q = memory::allocate_block(bytes);
  EXPECT_EQ(q, p) << "the cached block of that size comes back";
  EXPECT_EQ(memory::cached_bytes(), 0u);
  const std::size_t old = memory::cache_limit();
  memory::set_cache_limit(bytes / 2);
  memory::deallocate_block(q, bytes);
  EXPECT_EQ(memory::cached_bytes(), 0u) << "over the limit: returned to the system";
  memory::set_cache_limit(old);
}
#endif
