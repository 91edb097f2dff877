// Tests for ecs/storage.hpp: packed values beside the sparse set, swap-remove,
// random churn against a reference, change versions.
#include "ecs/storage.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace simhuman::ecs;

namespace {
struct Name {
  std::string value;
};
}  // namespace

TEST(Storage, SwapRemoveKeepsOtherElementsIntact) {
  Storage<Name> s;
  const Entity a{0, 0}, b{1, 0}, c{2, 0}, d{3, 0};
  s.emplace(a, "a");
  s.emplace(b, "b");
  s.emplace(c, "c");
  s.emplace(d, "d");
  s.erase(b);  // d moves into b's place
  ASSERT_EQ(s.size(), 3u);
  EXPECT_FALSE(s.contains(b));
  EXPECT_EQ(s.try_get(a)->value, "a");
  EXPECT_EQ(s.try_get(c)->value, "c");
  EXPECT_EQ(s.try_get(d)->value, "d");
  EXPECT_EQ(s.index_of(d), 1u);
  EXPECT_EQ(s.entities()[1], d);
  s.erase(d);  // the last-but-not-only element
  s.erase(a);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s.try_get(c)->value, "c");
  s.erase(c);
  EXPECT_TRUE(s.empty());
}

TEST(Storage, RemovingTheLastElementMovesNothing) {
  Storage<int> s;
  s.emplace(Entity{5, 0}, 50);
  s.emplace(Entity{6, 0}, 60);
  s.erase(Entity{6, 0});
  EXPECT_EQ(*s.try_get(Entity{5, 0}), 50);
  EXPECT_EQ(s.size(), 1u);
}

TEST(Storage, ManyAddsAndRemovesStayConsistent) {
  Storage<std::uint32_t> s;
  std::vector<bool> in(5000, false);
  std::uint32_t x = 12345;
  for (int step = 0; step < 50000; ++step) {
    x = x * 1664525u + 1013904223u;
    const std::uint32_t i = (x >> 8) % in.size();
    const Entity e{i, 0};
    if (in[i]) {
      s.erase(e);
      in[i] = false;
    } else {
      s.emplace(e, i * 10);
      in[i] = true;
    }
  }
  std::size_t count = 0;
  for (std::uint32_t i = 0; i < in.size(); ++i) {
    ASSERT_EQ(s.contains(Entity{i, 0}), static_cast<bool>(in[i]));
    if (in[i]) {
      ++count;
      ASSERT_EQ(*s.try_get(Entity{i, 0}), i * 10);
    }
  }
  EXPECT_EQ(s.size(), count);
  for (std::uint32_t k = 0; k < s.size(); ++k) EXPECT_EQ(s.at(k), s.entities()[k].index * 10);
}

TEST(Storage, VersionCountsStructuralChangesOnly) {
  Storage<int> s;
  const auto v0 = s.version();
  s.emplace(Entity{1, 0}, 1);
  EXPECT_GT(s.version(), v0);
  const auto v1 = s.version();
  *s.try_get(Entity{1, 0}) = 5;
  EXPECT_EQ(s.version(), v1);
}
