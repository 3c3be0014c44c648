#include "replay/table/table.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "replay/table/fifo_selector.h"
#include "replay/table/prioritized_selector.h"
#include "replay/table/uniform_selector.h"

namespace spirl::replay {
namespace {

Deadline FarDeadline() { return Clock::now() + std::chrono::seconds(30); }
Deadline PastDeadline() { return Clock::now() - std::chrono::seconds(1); }

std::unique_ptr<Table> MakeTable(int64_t capacity, RateLimiterOptions limiter,
                                 std::unique_ptr<ItemSelector> sampler = nullptr) {
  TableOptions options;
  options.name = "test";
  options.capacity = capacity;
  options.rate_limiter = limiter;
  options.seed = 123;
  if (!sampler) sampler = std::make_unique<UniformSelector>();
  StatusOr<std::unique_ptr<Table>> table =
      Table::Create(options, std::move(sampler), std::make_unique<FifoSelector>());
  EXPECT_TRUE(table.ok()) << table.status().ToString();
  return std::move(table).value();
}

TEST(TableTest, AssignsIncreasingKeysFromOne) {
  auto table = MakeTable(10, RateLimiterOptions::MinSize(1));
  for (Key expected = 1; expected <= 5; ++expected) {
    StatusOr<Key> key = table->Insert("item", 1.0, PastDeadline());
    ASSERT_TRUE(key.ok()) << key.status().ToString();
    EXPECT_EQ(*key, expected);
  }
  EXPECT_EQ(table->size(), 5);
}

TEST(TableTest, EvictsTheOldestItemsOnceFull) {
  auto table = MakeTable(3, RateLimiterOptions::MinSize(1));
  for (int i = 1; i <= 5; ++i) {
    ASSERT_TRUE(table->Insert("payload " + std::to_string(i), 1.0, PastDeadline()).ok());
  }
  const TableStats stats = table->stats();
  EXPECT_EQ(stats.size, 3);
  EXPECT_EQ(stats.capacity, 3);
  EXPECT_EQ(stats.inserts, 5);
  EXPECT_EQ(stats.evictions, 2);
  StatusOr<std::vector<SampledItem>> sampled = table->Sample(300, PastDeadline());
  ASSERT_TRUE(sampled.ok()) << sampled.status().ToString();
  std::set<Key> seen;
  for (const SampledItem& item : *sampled) {
    seen.insert(item.key);
    EXPECT_EQ(*item.payload, "payload " + std::to_string(item.key));
    EXPECT_EQ(item.table_size, 3);
  }
  EXPECT_EQ(seen, (std::set<Key>{3, 4, 5}));
}

TEST(TableTest, EvictionFollowsInsertionOrderNotPriority) {
  // The oldest items have the lowest priorities and the newest the highest, so a remover
  // that consulted the sampler (or priorities) would evict the wrong ones.
  auto table =
      MakeTable(3, RateLimiterOptions::MinSize(1), std::make_unique<PrioritizedSelector>(1.0));
  for (int i = 1; i <= 20; ++i) {
    ASSERT_TRUE(table->Insert(std::to_string(i), i * i, PastDeadline()).ok());
  }
  StatusOr<std::vector<SampledItem>> sampled = table->Sample(2000, PastDeadline());
  ASSERT_TRUE(sampled.ok());
  std::set<Key> seen;
  for (const SampledItem& item : *sampled) seen.insert(item.key);
  EXPECT_EQ(seen, (std::set<Key>{18, 19, 20}));
  EXPECT_EQ(table->stats().evictions, 17);
}

TEST(TableTest, SampleReportsProbabilityPriorityAndTimesSampled) {
  auto table =
      MakeTable(10, RateLimiterOptions::MinSize(1), std::make_unique<PrioritizedSelector>(1.0));
  ASSERT_TRUE(table->Insert("low", 1.0, PastDeadline()).ok());
  ASSERT_TRUE(table->Insert("high", 3.0, PastDeadline()).ok());
  StatusOr<std::vector<SampledItem>> sampled = table->Sample(1000, PastDeadline());
  ASSERT_TRUE(sampled.ok());
  ASSERT_EQ(sampled->size(), 1000u);
  std::map<Key, int64_t> last_times;
  int high = 0;
  for (const SampledItem& item : *sampled) {
    EXPECT_EQ(item.times_sampled, last_times[item.key] + 1);
    last_times[item.key] = item.times_sampled;
    if (item.key == 2) {
      ++high;
      EXPECT_EQ(*item.payload, "high");
      EXPECT_DOUBLE_EQ(item.probability, 0.75);
      EXPECT_EQ(item.priority, 3.0);
    } else {
      EXPECT_EQ(*item.payload, "low");
      EXPECT_DOUBLE_EQ(item.probability, 0.25);
    }
  }
  EXPECT_NEAR(high / 1000.0, 0.75, 0.05);
  EXPECT_EQ(table->stats().samples, 1000);
}

TEST(TableTest, UpdatePrioritiesChangesSamplingAndSkipsEvictedKeys) {
  auto table =
      MakeTable(2, RateLimiterOptions::MinSize(1), std::make_unique<PrioritizedSelector>(1.0));
  ASSERT_TRUE(table->Insert("x", 1.0, PastDeadline()).ok());  // key 1, evicted below
  ASSERT_TRUE(table->Insert("y", 1.0, PastDeadline()).ok());  // key 2
  ASSERT_TRUE(table->Insert("z", 1.0, PastDeadline()).ok());  // key 3
  const std::vector<KeyPriority> updates = {{1, 5.0}, {2, 0.0}, {3, 2.0}};
  StatusOr<int64_t> applied = table->UpdatePriorities(updates);
  ASSERT_TRUE(applied.ok());
  EXPECT_EQ(*applied, 2);
  EXPECT_EQ(table->stats().updates, 2);
  StatusOr<std::vector<SampledItem>> sampled = table->Sample(50, PastDeadline());
  ASSERT_TRUE(sampled.ok());
  for (const SampledItem& item : *sampled) {
    EXPECT_EQ(item.key, 3u);  // key 2 now has priority 0
    EXPECT_EQ(item.priority, 2.0);
    EXPECT_DOUBLE_EQ(item.probability, 1.0);
  }
}

TEST(TableTest, ABadPriorityIsRejectedAndChangesNothing) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  EXPECT_EQ(table->Insert("x", -1.0, PastDeadline()).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(table->Insert("x", std::nan(""), PastDeadline()).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(table->stats().inserts, 0);
  ASSERT_TRUE(table->Insert("x", 1.0, PastDeadline()).ok());
  const std::vector<KeyPriority> updates = {{1, 2.0}, {1, INFINITY}};
  EXPECT_EQ(table->UpdatePriorities(updates).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(table->stats().updates, 0);
  StatusOr<std::vector<SampledItem>> sampled = table->Sample(1, PastDeadline());
  ASSERT_TRUE(sampled.ok());
  EXPECT_EQ((*sampled)[0].priority, 1.0);
}

TEST(TableTest, ASamplerRejectionLeavesTheTableUnchanged) {
  // 1e200^2 overflows: the prioritized sampler refuses it before anything is evicted.
  auto table =
      MakeTable(1, RateLimiterOptions::MinSize(1), std::make_unique<PrioritizedSelector>(2.0));
  ASSERT_TRUE(table->Insert("kept", 1.0, PastDeadline()).ok());
  EXPECT_EQ(table->Insert("huge", 1e200, PastDeadline()).status().code(),
            StatusCode::kInvalidArgument);
  const TableStats stats = table->stats();
  EXPECT_EQ(stats.size, 1);
  EXPECT_EQ(stats.evictions, 0);
  StatusOr<std::vector<SampledItem>> sampled = table->Sample(1, PastDeadline());
  ASSERT_TRUE(sampled.ok());
  EXPECT_EQ(*(*sampled)[0].payload, "kept");
  EXPECT_EQ(*table->Insert("next", 1.0, PastDeadline()), 2u);  // no key was used up
}

TEST(TableTest, CreateRejectsInvalidOptions) {
  TableOptions options;
  options.capacity = 0;
  EXPECT_EQ(
      Table::Create(options, std::make_unique<UniformSelector>(), std::make_unique<FifoSelector>())
          .status()
          .code(),
      StatusCode::kInvalidArgument);
  options.capacity = 5;
  options.rate_limiter = RateLimiterOptions::MinSize(6);
  const Status below =
      Table::Create(options, std::make_unique<UniformSelector>(), std::make_unique<FifoSelector>())
          .status();
  EXPECT_EQ(below.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(below.message().find("min_size_to_sample"), std::string::npos) << below.message();
  options.rate_limiter = RateLimiterOptions::SampleToInsertRatio(4.0, 1, 1.0);  // too narrow
  EXPECT_EQ(
      Table::Create(options, std::make_unique<UniformSelector>(), std::make_unique<FifoSelector>())
          .status()
          .code(),
      StatusCode::kInvalidArgument);
}

TEST(TableTest, SampleNeedsAPositiveCount) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  ASSERT_TRUE(table->Insert("x", 1.0, PastDeadline()).ok());
  EXPECT_EQ(table->Sample(0, PastDeadline()).status().code(), StatusCode::kInvalidArgument);
}

TEST(TableTest, SamplingBelowMinSizeIsUnavailable) {
  auto table = MakeTable(10, RateLimiterOptions::MinSize(3));
  ASSERT_TRUE(table->Insert("a", 1.0, PastDeadline()).ok());
  ASSERT_TRUE(table->Insert("b", 1.0, PastDeadline()).ok());
  const Status status = table->Sample(1, PastDeadline()).status();
  EXPECT_EQ(status.code(), StatusCode::kUnavailable);
  EXPECT_NE(status.message().find("table 'test'"), std::string::npos) << status.message();
  ASSERT_TRUE(table->Insert("c", 1.0, PastDeadline()).ok());
  EXPECT_TRUE(table->Sample(1, PastDeadline()).ok());
}

TEST(TableTest, TheRateLimiterHoldsTheSamplesPerInsertRatio) {
  // 2 samples per insert, min size 2, error buffer 2: window [2, 6].
  auto table = MakeTable(100, RateLimiterOptions::SampleToInsertRatio(2.0, 2, 2.0));
  ASSERT_TRUE(table->Insert("a", 1.0, PastDeadline()).ok());
  ASSERT_TRUE(table->Insert("b", 1.0, PastDeadline()).ok());  // diff 4
  ASSERT_TRUE(table->Insert("c", 1.0, PastDeadline()).ok());  // diff 6
  EXPECT_EQ(table->Insert("d", 1.0, PastDeadline()).status().code(), StatusCode::kUnavailable);
  // diff 6 allows 4 samples (down to min_diff 2), not 5.
  EXPECT_EQ(table->Sample(5, PastDeadline()).status().code(), StatusCode::kUnavailable);
  // The failed call drew 4 of its 5 items; they stay counted.
  EXPECT_EQ(table->stats().samples, 4);
  EXPECT_TRUE(table->Insert("d", 1.0, PastDeadline()).ok());  // 8 - 4 = 4 <= 6
  EXPECT_TRUE(table->Sample(2, PastDeadline()).ok());         // 4 - 2 = 2 >= 2
  EXPECT_EQ(table->Sample(1, PastDeadline()).status().code(), StatusCode::kUnavailable);
}

TEST(TableTest, AClosedTableRejectsEveryCall) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  ASSERT_TRUE(table->Insert("x", 1.0, PastDeadline()).ok());
  table->Close();
  table->Close();  // idempotent
  EXPECT_TRUE(table->closed());
  EXPECT_EQ(table->Insert("y", 1.0, FarDeadline()).status().code(), StatusCode::kCancelled);
  EXPECT_EQ(table->Sample(1, FarDeadline()).status().code(), StatusCode::kCancelled);
  const std::vector<KeyPriority> updates = {{1, 2.0}};
  EXPECT_EQ(table->UpdatePriorities(updates).status().code(), StatusCode::kCancelled);
  EXPECT_EQ(table->stats().size, 1);
  EXPECT_NE(table->DebugString().find("closed"), std::string::npos);
}

}  // namespace
}  // namespace spirl::replay
