// Table behaviour across threads. Waiting is synchronised on the table's own counters of
// blocked callers (polled with a deadline), futures and deadlines; never on sleeps.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "replay/table/fifo_selector.h"
#include "replay/table/prioritized_selector.h"
#include "replay/table/table.h"
#include "replay/table/uniform_selector.h"

namespace spirl::replay {
namespace {

Deadline FarDeadline() { return Clock::now() + std::chrono::seconds(30); }

std::unique_ptr<Table> MakeTable(int64_t capacity, RateLimiterOptions limiter,
                                 std::unique_ptr<ItemSelector> sampler = nullptr) {
  TableOptions options;
  options.name = "threads";
  options.capacity = capacity;
  options.rate_limiter = limiter;
  options.seed = 7;
  if (!sampler) sampler = std::make_unique<UniformSelector>();
  StatusOr<std::unique_ptr<Table>> table =
      Table::Create(options, std::move(sampler), std::make_unique<FifoSelector>());
  EXPECT_TRUE(table.ok()) << table.status().ToString();
  return std::move(table).value();
}

// Yields until `done()` holds; false if it does not within 30 s.
template <typename Predicate>
bool Eventually(Predicate done) {
  const Deadline deadline = FarDeadline();
  while (!done()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::yield();
  }
  return true;
}

TEST(TableThreadsTest, ASamplerBlockedOnAnEmptyTableIsReleasedByAnInsert) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  const Deadline deadline = FarDeadline();  // must be released well before it
  auto sampled = std::async(std::launch::async, [&] { return table->Sample(1, deadline); });
  ASSERT_TRUE(Eventually([&] { return table->stats().waiting_samples == 1; }));
  ASSERT_TRUE(table->Insert("wake up", 1.0, FarDeadline()).ok());
  StatusOr<std::vector<SampledItem>> result = sampled.get();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_EQ(*(*result)[0].payload, "wake up");
  EXPECT_EQ(table->stats().waiting_samples, 0);
  EXPECT_LT(Clock::now(), deadline);
}

TEST(TableThreadsTest, CloseReleasesABlockedSamplerWithCancelled) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  auto sampled = std::async(std::launch::async, [&] { return table->Sample(1, kNoDeadline); });
  ASSERT_TRUE(Eventually([&] { return table->stats().waiting_samples == 1; }));
  table->Close();
  const Status status = sampled.get().status();
  EXPECT_EQ(status.code(), StatusCode::kCancelled);
  EXPECT_NE(status.message().find("closed"), std::string::npos) << status.message();
}

TEST(TableThreadsTest, CloseReleasesABlockedInserterWithCancelled) {
  auto table = MakeTable(8, RateLimiterOptions::SampleToInsertRatio(1.0, 1, 1.0));  // [0, 2]
  ASSERT_TRUE(table->Insert("a", 1.0, FarDeadline()).ok());
  ASSERT_TRUE(table->Insert("b", 1.0, FarDeadline()).ok());
  auto inserted =
      std::async(std::launch::async, [&] { return table->Insert("c", 1.0, kNoDeadline); });
  ASSERT_TRUE(Eventually([&] { return table->stats().waiting_inserts == 1; }));
  table->Close();
  EXPECT_EQ(inserted.get().status().code(), StatusCode::kCancelled);
  EXPECT_EQ(table->stats().inserts, 2);
}

TEST(TableThreadsTest, AShortDeadlineReturnsUnavailable) {
  auto table = MakeTable(4, RateLimiterOptions::MinSize(1));
  const Deadline deadline = Clock::now() + std::chrono::milliseconds(20);
  const Status status = table->Sample(1, deadline).status();
  EXPECT_GE(Clock::now(), deadline);
  EXPECT_EQ(status.code(), StatusCode::kUnavailable);
  EXPECT_NE(status.message().find("deadline passed"), std::string::npos) << status.message();
  EXPECT_EQ(table->stats().waiting_samples, 0);
}

TEST(TableThreadsTest, AnInserterBlockedByTheRatioIsReleasedByASample) {
  auto table = MakeTable(8, RateLimiterOptions::SampleToInsertRatio(1.0, 1, 1.0));  // [0, 2]
  ASSERT_TRUE(table->Insert("a", 1.0, FarDeadline()).ok());
  ASSERT_TRUE(table->Insert("b", 1.0, FarDeadline()).ok());
  const Deadline deadline = FarDeadline();
  auto inserted = std::async(std::launch::async, [&] { return table->Insert("c", 1.0, deadline); });
  ASSERT_TRUE(Eventually([&] { return table->stats().waiting_inserts == 1; }));
  ASSERT_TRUE(table->Sample(1, FarDeadline()).ok());
  StatusOr<Key> key = inserted.get();
  ASSERT_TRUE(key.ok()) << key.status().ToString();
  EXPECT_EQ(*key, 3u);
  EXPECT_LT(Clock::now(), deadline);
}

TEST(TableThreadsTest, ABatchLargerThanTheRatioWindowIsDrawnAsInsertsArrive) {
  // The window [0, 2] never allows 10 samples at once; the table draws them one by one
  // while the inserter keeps going.
  auto table = MakeTable(100, RateLimiterOptions::SampleToInsertRatio(1.0, 1, 1.0));
  const Deadline deadline = FarDeadline();
  auto sampled = std::async(std::launch::async, [&] { return table->Sample(10, deadline); });
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(table->Insert(std::to_string(i), 1.0, deadline).ok()) << i;
  }
  StatusOr<std::vector<SampledItem>> result = sampled.get();
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_EQ(result->size(), 10u);
  const TableStats stats = table->stats();
  EXPECT_EQ(stats.inserts, 10);
  EXPECT_EQ(stats.samples, 10);
  EXPECT_LT(Clock::now(), deadline);
}

TEST(TableThreadsTest, ConcurrentInsertsSamplesAndUpdatesKeepTheCountersConsistent) {
  constexpr int kInserters = 2;
  constexpr int kSamplers = 2;
  constexpr int kInsertsEach = 5000;
  constexpr int kBatch = 10;
  constexpr double kSamplesPerInsert = 2.0;
  constexpr int kCapacity = 100;
  constexpr int kSampledEach = kInserters * kInsertsEach * 2 / kSamplers;  // 10000
  auto table =
      MakeTable(kCapacity, RateLimiterOptions::SampleToInsertRatio(kSamplesPerInsert, 10, 50.0),
                std::make_unique<PrioritizedSelector>(0.6));

  // Every call shares one deadline; the whole run must finish well before it, so a lost
  // wake-up (a waiter only freed by its timeout) fails the last expectation.
  const Deadline deadline = FarDeadline();
  std::vector<std::future<std::map<Key, std::string>>> inserters;
  for (int t = 0; t < kInserters; ++t) {
    inserters.push_back(std::async(std::launch::async, [&, t] {
      std::map<Key, std::string> written;
      for (int i = 0; i < kInsertsEach; ++i) {
        // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
        std::string payload = std::to_string(t);
        payload += '/';
        payload += std::to_string(i);
        StatusOr<Key> key = table->Insert(payload, 1.0 + i % 7, deadline);
        if (!key.ok()) {
          ADD_FAILURE() << key.status().ToString();
          break;
        }
        written.emplace(*key, std::move(payload));
      }
      return written;
    }));
  }
  std::vector<std::future<std::vector<std::pair<Key, std::string>>>> samplers;
  for (int t = 0; t < kSamplers; ++t) {
    samplers.push_back(std::async(std::launch::async, [&] {
      std::vector<std::pair<Key, std::string>> read;
      while (static_cast<int>(read.size()) < kSampledEach) {
        StatusOr<std::vector<SampledItem>> batch = table->Sample(kBatch, deadline);
        if (!batch.ok()) {
          ADD_FAILURE() << batch.status().ToString();
          break;
        }
        std::vector<KeyPriority> updates;
        for (const SampledItem& item : *batch) {
          EXPECT_GT(item.probability, 0.0);
          EXPECT_LE(item.table_size, kCapacity);
          read.emplace_back(item.key, *item.payload);
          updates.push_back({item.key, 0.5 + item.times_sampled % 3});
        }
        if (!table->UpdatePriorities(updates).ok()) ADD_FAILURE() << "UpdatePriorities failed";
      }
      return read;
    }));
  }

  std::map<Key, std::string> written;
  for (auto& inserter : inserters) written.merge(inserter.get());
  int64_t sampled = 0;
  for (auto& sampler : samplers) {
    for (const auto& [key, payload] : sampler.get()) {
      ++sampled;
      auto it = written.find(key);
      ASSERT_NE(it, written.end()) << "sampled key " << key << " was never inserted";
      EXPECT_EQ(payload, it->second) << "key " << key;
    }
  }

  // Every key 1..N was handed out exactly once, and the counters add up.
  const int64_t total_inserts = int64_t{kInserters} * kInsertsEach;
  ASSERT_EQ(static_cast<int64_t>(written.size()), total_inserts);
  EXPECT_EQ(written.begin()->first, 1u);
  EXPECT_EQ(written.rbegin()->first, static_cast<Key>(total_inserts));
  const TableStats stats = table->stats();
  EXPECT_EQ(stats.inserts, total_inserts);
  EXPECT_EQ(stats.samples, sampled);
  EXPECT_EQ(stats.samples, int64_t{kSamplers} * kSampledEach);
  EXPECT_EQ(stats.size, kCapacity);
  EXPECT_EQ(stats.evictions, total_inserts - kCapacity);
  EXPECT_LE(stats.updates, stats.samples);
  EXPECT_EQ(stats.waiting_inserts, 0);
  EXPECT_EQ(stats.waiting_samples, 0);
  EXPECT_LT(Clock::now(), deadline);
}

}  // namespace
}  // namespace spirl::replay
