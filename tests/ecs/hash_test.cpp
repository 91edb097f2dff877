// Tests for World::hash and ecs/hash.hpp: state-only fingerprints.
#include <gtest/gtest.h>

#include "components/motion.hpp"
#include "ecs/world.hpp"

using namespace simhuman;
using namespace simhuman::ecs;

namespace {
struct Padded {
  char c;
  double d;  // 7 bytes of padding before d
};
struct Custom {
  int kept;
  int ignored;
};
void hash_append(Hasher& h, const Custom& c) { h.u64(static_cast<std::uint64_t>(c.kept)); }
}  // namespace

TEST(WorldHash, EqualStateEqualHashRegardlessOfStorageOrder) {
  World a, b;
  std::vector<Entity> ea, eb;
  for (int i = 0; i < 4; ++i) ea.push_back(a.create(Position{float(i), 0, 0}));
  for (int i = 0; i < 4; ++i) eb.push_back(b.create());
  for (int i = 3; i >= 0; --i) b.add<Position>(eb[i], float(i), 0.f, 0.f);  // other dense order
  EXPECT_EQ(a.hash<Position>(), b.hash<Position>());
  b.get<Position>(eb[2]).z = 1e-6f;
  EXPECT_NE(a.hash<Position>(), b.hash<Position>());
}

TEST(WorldHash, CoversOnlyTheChosenTypes) {
  World a, b;
  a.create(Position{1, 2, 3}, Velocity{1, 1, 1});
  b.create(Position{1, 2, 3}, Velocity{9, 9, 9});
  EXPECT_EQ(a.hash<Position>(), b.hash<Position>());
  EXPECT_NE((a.hash<Position, Velocity>()), (b.hash<Position, Velocity>()));
}

TEST(WorldHash, SeesEntityIdentityAndCount) {
  World a, b;
  a.create(Position{});
  const Entity gone = b.create();
  b.destroy(gone);
  b.create(Position{});  // same slot, next generation
  EXPECT_NE(a.hash<Position>(), b.hash<Position>());
}

TEST(WorldHash, PaddingDoesNotLeakIntoTheHash) {
  if (!kHashClearsPadding) GTEST_SKIP() << "this compiler lacks __builtin_clear_padding (documented in ecs/hash.hpp)";
  World a, b;
  Padded p1, p2;
  std::memset(&p1, 0x00, sizeof p1);
  std::memset(&p2, 0xFF, sizeof p2);
  p1.c = p2.c = 'x';
  p1.d = p2.d = 2.5;
  a.create(p1);
  b.create(p2);
  EXPECT_EQ(a.hash<Padded>(), b.hash<Padded>());
}

TEST(WorldHash, CustomHashAppendIsUsed) {
  World a, b;
  a.create(Custom{1, 2});
  b.create(Custom{1, 3});
  EXPECT_EQ(a.hash<Custom>(), b.hash<Custom>());
}
