// Table::InsertBatch: many items under one lock, resumable after the rate limiter's deadline.

#include <gtest/gtest.h>

#include "replay/table/fifo_selector.h"
#include "replay/table/table.h"
#include "replay/table/uniform_selector.h"

namespace spirl::replay {
namespace {

std::unique_ptr<Table> MakeTable(int64_t capacity, RateLimiterOptions limiter) {
  TableOptions options;
  options.capacity = capacity;
  options.rate_limiter = limiter;
  auto table =
      Table::Create(options, std::make_unique<UniformSelector>(), std::make_unique<FifoSelector>());
  EXPECT_TRUE(table.ok()) << table.status().ToString();
  return std::move(table).value();
}

std::vector<std::shared_ptr<const std::string>> Payloads(int n) {
  std::vector<std::shared_ptr<const std::string>> out;
  for (int i = 0; i < n; ++i)
    out.push_back(std::make_shared<const std::string>("item-" + std::to_string(i)));
  return out;
}

TEST(TableInsertBatchTest, StoresEveryItemWithConsecutiveKeysAndEvictsBeyondCapacity) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  std::vector<Key> keys;
  ASSERT_TRUE(table->InsertBatch(Payloads(6), 1.0, kNoDeadline, &keys).ok());
  EXPECT_EQ(keys, (std::vector<Key>{1, 2, 3, 4, 5, 6}));
  const TableStats stats = table->stats();
  EXPECT_EQ(stats.size, 4);
  EXPECT_EQ(stats.inserts, 6);
  EXPECT_EQ(stats.evictions, 2);
  const TableSnapshot snapshot = table->Snapshot();
  EXPECT_EQ(snapshot.items.front().key, 3u);
  EXPECT_EQ(*snapshot.items.front().payload, "item-2");
}

TEST(TableInsertBatchTest, StopsAtTheRateLimiterDeadlineAndResumesWithTheSameKeys) {
  // spi 1, min size 2, buffer 1: inserts stop at inserts - samples = 3 until something samples.
  auto table = MakeTable(100, RateLimiterOptions::SampleToInsertRatio(1.0, 2, 1.0));
  const auto payloads = Payloads(5);
  std::vector<Key> keys;
  const Status blocked = table->InsertBatch(payloads, 1.0, Clock::now(), &keys);
  EXPECT_EQ(blocked.code(), StatusCode::kUnavailable) << blocked.ToString();
  EXPECT_EQ(keys.size(), 3u);
  ASSERT_TRUE(table->Sample(2, kNoDeadline).ok());
  ASSERT_TRUE(table->InsertBatch(payloads, 1.0, Clock::now(), &keys).ok());
  EXPECT_EQ(keys, (std::vector<Key>{1, 2, 3, 4, 5}));
  EXPECT_EQ(table->size(), 5);
}

TEST(TableInsertBatchTest, CloseCancelsABlockedBatch) {
  auto table = MakeTable(100, RateLimiterOptions::SampleToInsertRatio(1.0, 2, 1.0));
  table->Close();
  std::vector<Key> keys;
  EXPECT_EQ(table->InsertBatch(Payloads(2), 1.0, kNoDeadline, &keys).code(),
            StatusCode::kCancelled);
  EXPECT_TRUE(keys.empty());
}

}  // namespace
}  // namespace spirl::replay
