#include "replay/table/table_snapshot.h"

#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "replay/table/fifo_selector.h"
#include "replay/table/prioritized_selector.h"
#include "replay/table/table.h"

namespace spirl::replay {
namespace {

Deadline PastDeadline() { return Clock::now() - std::chrono::seconds(1); }

std::unique_ptr<Table> MakeTable(int64_t capacity, RateLimiterOptions limiter) {
  TableOptions options;
  options.name = "snapshot";
  options.capacity = capacity;
  options.rate_limiter = limiter;
  StatusOr<std::unique_ptr<Table>> table = Table::Create(
      options, std::make_unique<PrioritizedSelector>(1.0), std::make_unique<FifoSelector>());
  EXPECT_TRUE(table.ok()) << table.status().ToString();
  return std::move(table).value();
}

TEST(TableSnapshotTest, SnapshotHoldsItemsInKeyOrderWithCounters) {
  auto table = MakeTable(3, RateLimiterOptions::MinSize(1));
  for (int i = 1; i <= 5; ++i) {
    ASSERT_TRUE(table->Insert(std::to_string(i) + "p", i, PastDeadline()).ok());
  }
  ASSERT_TRUE(table->Sample(4, PastDeadline()).ok());
  const TableSnapshot snapshot = table->Snapshot();
  ASSERT_EQ(snapshot.items.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(snapshot.items[i].key, 3 + i);
    EXPECT_EQ(*snapshot.items[i].payload, std::to_string(3 + i) + "p");
    EXPECT_EQ(snapshot.items[i].priority, 3.0 + i);
  }
  EXPECT_EQ(snapshot.next_key, 6u);
  EXPECT_EQ(snapshot.inserts, 5);
  EXPECT_EQ(snapshot.samples, 4);
  EXPECT_EQ(snapshot.evictions, 2);
}

TEST(TableSnapshotTest, RestoreResumesKeysEvictionOrderPrioritiesAndTheRateLimiter) {
  // 1 sample per insert, min size 2, error buffer 2: window [0, 4].
  const RateLimiterOptions limiter = RateLimiterOptions::SampleToInsertRatio(1.0, 2, 2.0);
  auto original = MakeTable(3, limiter);
  ASSERT_TRUE(original->Insert("a", 1.0, PastDeadline()).ok());
  ASSERT_TRUE(original->Insert("b", 0.0, PastDeadline()).ok());
  ASSERT_TRUE(original->Insert("c", 3.0, PastDeadline()).ok());
  ASSERT_TRUE(original->Insert("d", 1.0, PastDeadline()).ok());  // evicts a; diff 4
  const TableSnapshot snapshot = original->Snapshot();

  auto restored = MakeTable(3, limiter);
  ASSERT_TRUE(restored->Restore(snapshot).ok());
  const TableStats stats = restored->stats();
  EXPECT_EQ(stats.size, 3);
  EXPECT_EQ(stats.inserts, 4);
  EXPECT_EQ(stats.evictions, 1);
  // The limiter resumed at diff 4: no insert until something is sampled.
  EXPECT_EQ(restored->Insert("e", 1.0, PastDeadline()).status().code(), StatusCode::kUnavailable);
  StatusOr<std::vector<SampledItem>> sampled = restored->Sample(4, PastDeadline());
  ASSERT_TRUE(sampled.ok()) << sampled.status().ToString();
  for (const SampledItem& item : *sampled) {
    EXPECT_NE(item.key, 2u);  // priority 0
    EXPECT_DOUBLE_EQ(item.probability, item.key == 3 ? 0.75 : 0.25);
  }
  // Keys continue, and the next eviction takes the oldest restored item (key 2).
  StatusOr<Key> key = restored->Insert("e", 1.0, PastDeadline());
  ASSERT_TRUE(key.ok()) << key.status().ToString();
  EXPECT_EQ(*key, 5u);
  std::set<Key> keys;
  for (const TableSnapshot::Item& item : restored->Snapshot().items) keys.insert(item.key);
  EXPECT_EQ(keys, (std::set<Key>{3, 4, 5}));
}

TEST(TableSnapshotTest, RestoreRejectsAUsedTableAndInconsistentSnapshots) {
  auto source = MakeTable(4, RateLimiterOptions::MinSize(1));
  ASSERT_TRUE(source->Insert("a", 1.0, PastDeadline()).ok());
  ASSERT_TRUE(source->Insert("b", 1.0, PastDeadline()).ok());
  const TableSnapshot good = source->Snapshot();

  EXPECT_EQ(source->Restore(good).code(), StatusCode::kFailedPrecondition);

  TableSnapshot too_many = good;
  auto small = MakeTable(1, RateLimiterOptions::MinSize(1));
  EXPECT_EQ(small->Restore(too_many).code(), StatusCode::kInvalidArgument);

  TableSnapshot unordered = good;
  std::swap(unordered.items[0], unordered.items[1]);
  EXPECT_EQ(MakeTable(4, RateLimiterOptions::MinSize(1))->Restore(unordered).code(),
            StatusCode::kInvalidArgument);

  TableSnapshot miscounted = good;
  miscounted.inserts = 7;
  EXPECT_EQ(MakeTable(4, RateLimiterOptions::MinSize(1))->Restore(miscounted).code(),
            StatusCode::kInvalidArgument);

  TableSnapshot bad_priority = good;
  bad_priority.items[1].priority = -1.0;
  auto target = MakeTable(4, RateLimiterOptions::MinSize(1));
  EXPECT_EQ(target->Restore(bad_priority).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(target->size(), 0);
  EXPECT_TRUE(target->Restore(good).ok());  // a rejected restore left it unused
  EXPECT_EQ(target->size(), 2);
}

TEST(TableSnapshotTest, SnapshotsTakenWhileInsertingAreConsistent) {
  auto table = MakeTable(64, RateLimiterOptions::MinSize(1));
  const Deadline deadline = Clock::now() + std::chrono::seconds(30);
  auto inserter = std::async(std::launch::async, [&] {
    for (int i = 0; i < 5000; ++i) {
      if (!table->Insert(std::to_string(i), 1.0, deadline).ok()) return false;
    }
    return true;
  });
  int snapshots = 0;
  bool done = false;
  while (!done) {
    // Read `done` first: the snapshot after it is taken once every insert has finished.
    done = inserter.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
    const TableSnapshot snapshot = table->Snapshot();
    ++snapshots;
    ASSERT_EQ(static_cast<int64_t>(snapshot.items.size()), snapshot.inserts - snapshot.evictions);
    ASSERT_EQ(snapshot.next_key, static_cast<Key>(snapshot.inserts) + 1);
    for (size_t i = 0; i < snapshot.items.size(); ++i) {
      // The newest items, contiguous keys ending at next_key - 1.
      ASSERT_EQ(snapshot.items[i].key, snapshot.next_key - snapshot.items.size() + i);
      ASSERT_EQ(*snapshot.items[i].payload, std::to_string(snapshot.items[i].key - 1));
    }
    if (done) {
      EXPECT_EQ(snapshot.inserts, 5000);
    }
  }
  EXPECT_TRUE(inserter.get());
  EXPECT_GE(snapshots, 1);
}

}  // namespace
}  // namespace spirl::replay
