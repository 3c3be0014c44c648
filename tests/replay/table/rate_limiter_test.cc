#include "replay/table/rate_limiter.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <future>
#include <thread>

#include "common/sync/mutex.h"

namespace spirl::replay {
namespace {

Deadline FarDeadline() { return Clock::now() + std::chrono::seconds(30); }
Deadline PastDeadline() { return Clock::now() - std::chrono::seconds(1); }

TEST(RateLimiterTest, BlocksSamplesUntilMinSizeReached) {
  RateLimiter limiter(RateLimiterOptions::MinSize(3));
  for (int i = 0; i < 3; ++i) {
    EXPECT_FALSE(limiter.CanSample()) << "after " << i << " inserts";
    ASSERT_TRUE(limiter.CanInsert());
    limiter.Insert();
  }
  EXPECT_TRUE(limiter.CanSample());
  EXPECT_TRUE(limiter.CanSample(1000000));  // MinSize enforces no ratio
}

TEST(RateLimiterTest, InsertsAreAlwaysAllowedWhileFillingUp) {
  // A window whose max_diff (2) the ratio rule would pass on the third insert: the
  // filling-up rule still lets the table reach min_size_to_sample (5) items.
  RateLimiterOptions options;
  options.samples_per_insert = 1.0;
  options.min_size_to_sample = 5;
  options.min_diff = -10.0;
  options.max_diff = 2.0;
  RateLimiter limiter(options);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(limiter.CanInsert()) << "insert " << i;
    limiter.Insert();
  }
  EXPECT_EQ(limiter.diff(), 5.0);
  EXPECT_FALSE(limiter.CanInsert());  // 6 > 2 and the table is past min size
  EXPECT_TRUE(limiter.CanSample(4));  // 5 - 4 = 1 >= -10
}

TEST(RateLimiterTest, TheRatioWindowIsCentredOnTheDiffAtMinSize) {
  // spi 1, min size 5, error buffer 1: window [4, 6].
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(1.0, 5, 1.0));
  EXPECT_EQ(limiter.options().min_diff, 4.0);
  EXPECT_EQ(limiter.options().max_diff, 6.0);
  limiter.Insert(5);
  EXPECT_TRUE(limiter.CanInsert());   // 6 <= 6
  EXPECT_TRUE(limiter.CanSample(1));  // 4 >= 4
  EXPECT_FALSE(limiter.CanSample(2));
  limiter.Insert();
  EXPECT_FALSE(limiter.CanInsert());  // 7 > 6
}

TEST(RateLimiterTest, WindowEdgesAreInclusive) {
  // spi 1, min size 1, error buffer 2: window [-1, 3].
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(1.0, 1, 2.0));
  EXPECT_EQ(limiter.options().min_diff, -1.0);
  EXPECT_EQ(limiter.options().max_diff, 3.0);
  limiter.Insert(3);  // diff 3 == max_diff
  EXPECT_FALSE(limiter.CanInsert());
  limiter.Sample(1);                 // diff 2
  EXPECT_TRUE(limiter.CanInsert());  // 3 <= 3
  // Samples may take diff down to exactly min_diff: 2 - 3 == -1.
  EXPECT_TRUE(limiter.CanSample(3));
  EXPECT_FALSE(limiter.CanSample(4));
  EXPECT_EQ(limiter.MaxSamplesNow(100), 3);
  EXPECT_EQ(limiter.MaxSamplesNow(2), 2);
}

TEST(RateLimiterTest, KeepsSamplesPerInsertWithinTheErrorBuffer) {
  // spi 2, min size 2, error buffer 3: offset 4, window [1, 7].
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(2.0, 2, 3.0));
  limiter.Insert(2);
  EXPECT_EQ(limiter.diff(), 4.0);
  EXPECT_TRUE(limiter.CanInsert());  // 6 <= 7
  limiter.Insert();
  EXPECT_FALSE(limiter.CanInsert());         // 8 > 7
  EXPECT_EQ(limiter.MaxSamplesNow(100), 5);  // 6 - 5 == 1
  limiter.Sample(5);
  EXPECT_FALSE(limiter.CanSample());
  EXPECT_TRUE(limiter.CanInsert());  // 8 - 5 = 3 <= 7
  EXPECT_EQ(limiter.MaxSamplesNow(100), 0);
}

TEST(RateLimiterTest, FractionalSamplesPerInsert) {
  // One sample per two inserts, min size 1, error buffer 1: window [-0.5, 1.5].
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(0.5, 1, 1.0));
  limiter.Insert(1);                  // diff 0.5
  EXPECT_TRUE(limiter.CanSample(1));  // -0.5 >= -0.5
  EXPECT_FALSE(limiter.CanSample(2));
  limiter.Sample(1);  // diff -0.5
  EXPECT_FALSE(limiter.CanSample());
  limiter.Insert(1);                  // diff 0
  EXPECT_FALSE(limiter.CanSample());  // -1 < -0.5
  limiter.Insert(1);                  // diff 0.5
  EXPECT_TRUE(limiter.CanSample());
}

TEST(RateLimiterTest, DeletesReopenTheFillingUpPhase) {
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(1.0, 2, 1.0));  // [1, 3]
  limiter.Insert(3);                                                          // diff 3, size 3
  EXPECT_FALSE(limiter.CanInsert());
  limiter.Delete(2);  // size 1: size + 1 <= 2
  EXPECT_EQ(limiter.size(), 1);
  EXPECT_TRUE(limiter.CanInsert());
  EXPECT_FALSE(limiter.CanSample());  // below min size again
}

TEST(RateLimiterTest, ValidateRejectsBadOptions) {
  EXPECT_TRUE(RateLimiterOptions::MinSize(1).Validate().ok());
  EXPECT_EQ(RateLimiterOptions::MinSize(0).Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RateLimiterOptions::SampleToInsertRatio(0.0, 1, 10).Validate().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(RateLimiterOptions::SampleToInsertRatio(-1.0, 1, 10).Validate().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(RateLimiterOptions::SampleToInsertRatio(std::nan(""), 1, 10).Validate().code(),
            StatusCode::kInvalidArgument);
  RateLimiterOptions inverted = RateLimiterOptions::MinSize(1);
  inverted.min_diff = 5;
  inverted.max_diff = 4;
  EXPECT_EQ(inverted.Validate().code(), StatusCode::kInvalidArgument);
  // The window must be at least spi + 1 wide: 2 * 1.5 == 2 + 1 is the narrowest allowed.
  EXPECT_TRUE(RateLimiterOptions::SampleToInsertRatio(2.0, 1, 1.5).Validate().ok());
  const Status narrow = RateLimiterOptions::SampleToInsertRatio(2.0, 1, 1.49).Validate();
  EXPECT_EQ(narrow.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(narrow.message().find("block each other forever"), std::string::npos)
      << narrow.message();
}

TEST(RateLimiterTest, TheNarrowestValidWindowNeverDeadlocks) {
  // Alternate greedily: insert while allowed, else sample. With a valid window one of the
  // two must always be possible.
  for (double spi : {0.25, 1.0, 3.0, 7.5}) {
    RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(spi, 4, (spi + 1.0) / 2.0));
    for (int step = 0; step < 10000; ++step) {
      if (limiter.CanInsert()) {
        limiter.Insert();
      } else {
        ASSERT_TRUE(limiter.CanSample())
            << "spi " << spi << " deadlocked at step " << step << ": " << limiter.DebugString();
        limiter.Sample();
      }
    }
    EXPECT_NEAR(static_cast<double>(limiter.samples()) / limiter.inserts(), spi, 0.01 * spi);
  }
}

TEST(RateLimiterTest, AwaitWithAPastDeadlineIsATry) {
  Mutex mu;
  MutexLock lock(&mu);
  RateLimiter limiter(RateLimiterOptions::MinSize(1));
  const Status blocked = limiter.AwaitCanSample(lock, PastDeadline());
  EXPECT_EQ(blocked.code(), StatusCode::kUnavailable);
  EXPECT_NE(blocked.message().find("deadline passed"), std::string::npos) << blocked.message();
  EXPECT_TRUE(lock.owns_lock());
  EXPECT_TRUE(limiter.AwaitCanInsert(lock, PastDeadline()).ok());
  limiter.Insert();
  EXPECT_TRUE(limiter.AwaitCanSample(lock, PastDeadline()).ok());
}

TEST(RateLimiterTest, AShortDeadlineReturnsUnavailableAfterWaiting) {
  Mutex mu;
  MutexLock lock(&mu);
  RateLimiter limiter(RateLimiterOptions::MinSize(1));
  const Deadline deadline = Clock::now() + std::chrono::milliseconds(20);
  EXPECT_EQ(limiter.AwaitCanSample(lock, deadline).code(), StatusCode::kUnavailable);
  EXPECT_GE(Clock::now(), deadline);
  EXPECT_EQ(limiter.waiting_samples(), 0);
}

TEST(RateLimiterTest, ABlockedSamplerIsReleasedByAnInsert) {
  Mutex mu;
  RateLimiter limiter(RateLimiterOptions::MinSize(1));
  // Released by the insert, well before this deadline: a wake-up that came only from the
  // timeout's re-check would fail the last expectation below.
  const Deadline deadline = FarDeadline();
  std::promise<void> about_to_wait;
  auto result = std::async(std::launch::async, [&] {
    MutexLock lock(&mu);
    about_to_wait.set_value();  // still holding the lock: it is only released inside the wait
    return limiter.AwaitCanSample(lock, deadline);
  });
  about_to_wait.get_future().wait();
  {
    MutexLock lock(&mu);  // acquired only once the sampler is waiting
    EXPECT_EQ(limiter.waiting_samples(), 1);
    limiter.Insert();
  }
  EXPECT_TRUE(result.get().ok());
  EXPECT_EQ(limiter.waiting_samples(), 0);
  EXPECT_LT(Clock::now(), deadline);
}

TEST(RateLimiterTest, ABlockedInserterIsReleasedByASample) {
  Mutex mu;
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(1.0, 1, 1.0));  // [0, 2]
  limiter.Insert(2);
  ASSERT_FALSE(limiter.CanInsert());
  const Deadline deadline = FarDeadline();
  std::promise<void> about_to_wait;
  auto result = std::async(std::launch::async, [&] {
    MutexLock lock(&mu);
    about_to_wait.set_value();
    return limiter.AwaitCanInsert(lock, deadline);
  });
  about_to_wait.get_future().wait();
  {
    MutexLock lock(&mu);
    EXPECT_EQ(limiter.waiting_inserts(), 1);
    limiter.Sample();
  }
  EXPECT_TRUE(result.get().ok());
  EXPECT_LT(Clock::now(), deadline);
}

TEST(RateLimiterTest, CancelReleasesWaitersWithCancelledAndStaysCancelled) {
  Mutex mu;
  RateLimiter limiter(RateLimiterOptions::MinSize(1));
  std::promise<void> about_to_wait;
  auto result = std::async(std::launch::async, [&] {
    MutexLock lock(&mu);
    about_to_wait.set_value();
    return limiter.AwaitCanSample(lock, kNoDeadline);
  });
  about_to_wait.get_future().wait();
  {
    MutexLock lock(&mu);
    limiter.Cancel();
  }
  EXPECT_EQ(result.get().code(), StatusCode::kCancelled);
  MutexLock lock(&mu);
  EXPECT_TRUE(limiter.cancelled());
  EXPECT_EQ(limiter.AwaitCanInsert(lock, FarDeadline()).code(), StatusCode::kCancelled);
}

}  // namespace
}  // namespace spirl::replay
