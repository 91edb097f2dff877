// Tests for ecs/sparse_set.hpp: generation-checked lookups and paging at high indices
// (exercised through Storage, the sparse set's only concrete user).
#include "ecs/sparse_set.hpp"

#include <gtest/gtest.h>

#include "ecs/storage.hpp"

using namespace simhuman::ecs;

TEST(SparseSet, LookupWithOtherGenerationMisses) {
  Storage<int> s;
  s.emplace(Entity{7, 3}, 1);
  EXPECT_TRUE(s.contains(Entity{7, 3}));
  EXPECT_FALSE(s.contains(Entity{7, 2}));
  EXPECT_FALSE(s.contains(Entity{7, 4}));
  EXPECT_EQ(s.try_get(Entity{7, 4}), nullptr);
}

TEST(SparseSet, HighIndicesAllocateOnlyTheirPage) {
  Storage<int> s;
  const Entity far{3'000'000'000u, 0};
  s.emplace(far, 9);
  EXPECT_TRUE(s.contains(far));
  EXPECT_FALSE(s.contains(Entity{0, 0}));
  EXPECT_FALSE(s.contains(Entity{2'999'999'999u, 0}));
  EXPECT_EQ(*s.try_get(far), 9);
}
