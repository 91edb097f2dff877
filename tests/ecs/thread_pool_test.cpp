// Tests for ecs/thread_pool.hpp: parallel_for coverage, nesting, exceptions.
#include "ecs/thread_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

using namespace simhuman::ecs;

TEST(ThreadPool, ParallelForCoversEveryIndexOnce) {
  for (unsigned threads : {1u, 2u, 4u}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    std::vector<int> hits(10007, 0);
    pool.parallel_for(hits.size(), 100, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) ++hits[i];
    });
    for (std::size_t i = 0; i < hits.size(); ++i) ASSERT_EQ(hits[i], 1) << "index " << i << ", threads " << threads;
  }
}

TEST(ThreadPool, NestedParallelForDoesNotDeadlock) {
  ThreadPool pool(2);
  std::atomic<long> sum{0};
  pool.parallel_for(8, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      pool.parallel_for(1000, 10, [&](std::size_t b2, std::size_t e2) { sum += static_cast<long>(e2 - b2); });
  });
  EXPECT_EQ(sum.load(), 8000);
}

TEST(ThreadPool, FirstExceptionIsRethrownAfterAllChunksEnd) {
  ThreadPool pool(3);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.parallel_for(100, 1,
                                 [&](std::size_t b, std::size_t) {
                                   ++ran;
                                   if (b == 37) throw std::runtime_error("chunk 37");
                                 }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 100) << "the other chunks still ran";
}

TEST(ThreadPool, SubmitAndHelpUntil) {
  ThreadPool pool(2);
  std::atomic<int> done{0};
  for (int i = 0; i < 50; ++i)
    pool.submit([&] {
      ++done;
      pool.notify();
    });
  pool.help_until([&] { return done.load() == 50; });
  EXPECT_EQ(done.load(), 50);
}
