// Tests for ecs/resources.hpp: the seeded generator and the configuration store.
#include "ecs/resources.hpp"

#include <gtest/gtest.h>

using namespace simhuman::ecs;

TEST(Rng, SameSeedSameSequenceAndKnownFirstValues) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next_u32(), b.next_u32());
  Rng d(42);
  bool differs = false;
  for (int i = 0; i < 10; ++i) differs = differs || d.next_u32() != c.next_u32();
  EXPECT_TRUE(differs);
  // The canonical PCG32 demo (seed 42, stream 54) starts with these values.
  Rng pcg(42, 54);
  EXPECT_EQ(pcg.next_u32(), 0xa15c02b7u);
  EXPECT_EQ(pcg.next_u32(), 0x7b47f409u);
  EXPECT_EQ(pcg.next_u32(), 0xba1d3330u);
}

TEST(Rng, DistributionsStayInRange) {
  Rng r(7);
  double sum = 0, sq = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_LT(r.below(10), 10u);
    const double g = r.normal();
    sum += g;
    sq += g * g;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.05);
  EXPECT_NEAR(sq / n, 1.0, 0.05);
}

TEST(Config, NumbersParseStrictly) {
  Config c;
  c.set("dt", "0.5");
  c.set("junk", "0.5s");
  c.set("nan", "nan");
  EXPECT_DOUBLE_EQ(c.number("dt", 0), 0.5);
  EXPECT_DOUBLE_EQ(c.number("absent", 3), 3);
  EXPECT_THROW(c.number("junk", 0), Error);
  EXPECT_THROW(c.number("nan", 0), Error);
  EXPECT_EQ(c.get("dt").value(), "0.5");
  EXPECT_FALSE(c.get("absent").has_value());
}
