#include "collect/ordered_work_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace spirl::collect {
namespace {

TEST(OrderedWorkPoolTest, HandsTheResultsOverInIndexOrderWhateverTheWorkersTiming) {
  std::atomic<int> workers_made{0};
  OrderedWorkPool<int64_t> pool(4, /*window=*/8, [&] {
    ++workers_made;
    return [](int64_t index) {
      // Later indices finish first often: odd ones yield a while.
      for (int i = 0; i < (index % 2 ? 2000 : 0); ++i) std::this_thread::yield();
      return index * index;
    };
  });
  for (int64_t k = 0; k < 100; ++k) {
    EXPECT_EQ(pool.next_index(), k);
    EXPECT_EQ(pool.Next(), k * k);
  }
  EXPECT_EQ(workers_made.load(), 4);
}

TEST(OrderedWorkPoolTest, WorkersClaimNoMoreThanTheWindowAheadOfTheConsumer) {
  constexpr int64_t kWindow = 3;
  std::atomic<int64_t> taking{0};  // Next() calls begun: at least the pool's drained count
  std::atomic<bool> within{true};
  OrderedWorkPool<int64_t> pool(2, kWindow, [&] {
    return [&](int64_t index) {
      if (index >= taking.load() + kWindow) within = false;
      return index;
    };
  });
  for (int64_t k = 0; k < 200; ++k) {
    ++taking;
    ASSERT_EQ(pool.Next(), k);
  }
  EXPECT_TRUE(within.load());
}

TEST(OrderedWorkPoolTest, ClaimsNothingAtOrAboveTheLimitUntilItIsRaised) {
  std::atomic<int64_t> limit{3};
  std::atomic<bool> below{true};
  OrderedWorkPool<int64_t> pool(
      2, /*window=*/16,
      [&] {
        return [&](int64_t index) {
          if (index >= limit.load()) below = false;
          return index;
        };
      },
      /*limit=*/3);
  for (int64_t k = 0; k < 3; ++k) EXPECT_EQ(pool.Next(), k);
  pool.RaiseLimit(1);  // lower than the current limit: ignored
  limit = 5;
  pool.RaiseLimit(5);
  EXPECT_EQ(pool.Next(), 3);
  EXPECT_EQ(pool.Next(), 4);
  EXPECT_TRUE(below.load());
}

TEST(OrderedWorkPoolTest, DestroyingThePoolWithResultsNotTakenJoinsItsWorkers) {
  std::atomic<int64_t> computed{0};
  {
    OrderedWorkPool<int64_t> pool(2, /*window=*/4, [&] {
      return [&](int64_t index) {
        ++computed;
        return index;
      };
    });
    EXPECT_EQ(pool.Next(), 0);
  }
  // The workers stopped: at most the window past the one item taken was ever computed.
  EXPECT_LE(computed.load(), 1 + 4);
}

}  // namespace
}  // namespace spirl::collect
