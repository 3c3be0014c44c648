// The replay's insert log: records round-trip, segments list in order, a replay hands back
// every batch, a torn newest segment is cut where the tear starts, corruption in an older
// segment is refused naming the file, and segments before a checkpoint's are deleted.

#include "replay/server/insert_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/io/temp_dir.h"

namespace spirl::replay {
namespace {

LoggedBatch Batch(const std::string& client, uint64_t sequence, int transitions) {
  LoggedBatch b;
  b.client_id = client;
  b.sequence = sequence;
  b.env_steps = 10u * static_cast<uint64_t>(transitions);
  b.newest_policy_version = sequence + 100;
  for (int i = 0; i < transitions; ++i) {
    b.transitions.push_back(std::make_shared<const std::string>("t" + std::to_string(sequence) +
                                                                "." + std::to_string(i)));
  }
  return b;
}

std::vector<LoggedBatch> ReplayAll(const std::string& dir, uint64_t from,
                                   InsertLogReplay* summary = nullptr) {
  std::vector<LoggedBatch> out;
  auto r = ReplayInsertLog(dir, from, [&](LoggedBatch&& b) {
    out.push_back(std::move(b));
    return OkStatus();
  });
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (r.ok() && summary != nullptr) *summary = *r;
  return out;
}

class InsertLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto dir = io::TempDirectory::Create("spirl_insert_log_");
    ASSERT_TRUE(dir.ok());
    dir_ = std::make_unique<io::TempDirectory>(std::move(dir).value());
    log_dir_ = dir_->File("replay");
  }
  std::unique_ptr<io::TempDirectory> dir_;
  std::string log_dir_;
};

TEST_F(InsertLogTest, ARecordRoundTripsAndTruncationsAreRefused) {
  const LoggedBatch b = Batch("actor-3", 42, 3);
  const std::string bytes = EncodeLoggedBatch(b);
  auto decoded = DecodeLoggedBatch(bytes);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->client_id, "actor-3");
  EXPECT_EQ(decoded->sequence, 42u);
  EXPECT_EQ(decoded->env_steps, 30u);
  EXPECT_EQ(decoded->newest_policy_version, 142u);
  ASSERT_EQ(decoded->transitions.size(), 3u);
  EXPECT_EQ(*decoded->transitions[2], "t42.2");
  for (size_t cut : {size_t{0}, size_t{3}, size_t{10}, bytes.size() - 1}) {
    auto bad = DecodeLoggedBatch(std::string_view(bytes).substr(0, cut));
    EXPECT_EQ(bad.status().code(), StatusCode::kDataLoss) << "cut at " << cut;
  }
  EXPECT_EQ(DecodeLoggedBatch(bytes + "x").status().code(), StatusCode::kDataLoss);
}

TEST_F(InsertLogTest, SyncedBatchesReplayInOrderAcrossRotations) {
  auto log = InsertLog::Open(log_dir_, 1);
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  ASSERT_TRUE((*log)->Append(Batch("a", 1, 2)).ok());
  ASSERT_TRUE((*log)->Append(Batch("b", 1, 1)).ok());
  ASSERT_TRUE((*log)->Sync().ok());
  EXPECT_EQ((*log)->syncs(), 1u);
  auto next = (*log)->Rotate();
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(*next, 2u);
  ASSERT_TRUE((*log)->Append(Batch("a", 2, 4)).ok());
  ASSERT_TRUE((*log)->Sync().ok());
  EXPECT_EQ(ListInsertLogSegments(log_dir_), (std::vector<uint64_t>{1, 2}));

  InsertLogReplay summary;
  std::vector<LoggedBatch> all = ReplayAll(log_dir_, 0, &summary);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].client_id, "a");
  EXPECT_EQ(all[1].client_id, "b");
  EXPECT_EQ(all[2].sequence, 2u);
  EXPECT_EQ(all[2].transitions.size(), 4u);
  EXPECT_EQ(summary.segments, 2u);
  EXPECT_EQ(summary.last_segment, 2u);
  EXPECT_EQ(summary.torn_tail_bytes, 0u);
  // From segment 2 on: what a checkpoint taken at the rotation does not hold.
  EXPECT_EQ(ReplayAll(log_dir_, 2).size(), 1u);

  auto deleted = DeleteInsertLogSegmentsBefore(log_dir_, 2);
  ASSERT_TRUE(deleted.ok());
  EXPECT_EQ(*deleted, 1);
  EXPECT_EQ(ListInsertLogSegments(log_dir_), (std::vector<uint64_t>{2}));
}

TEST_F(InsertLogTest, ATornNewestSegmentIsCutWhereTheTearStarts) {
  {
    auto log = InsertLog::Open(log_dir_, 1);
    ASSERT_TRUE(log.ok());
    ASSERT_TRUE((*log)->Append(Batch("a", 1, 2)).ok());
    ASSERT_TRUE((*log)->Append(Batch("a", 2, 2)).ok());
    ASSERT_TRUE((*log)->Sync().ok());
  }
  const std::string path = InsertLogSegmentPath(log_dir_, 1);
  const uint64_t intact = std::filesystem::file_size(path);
  {
    std::ofstream out(path, std::ios::binary | std::ios::app);
    const std::string half = EncodeLoggedBatch(Batch("a", 3, 2)).substr(0, 9);
    out.write("\x20\x00\x00\x00\x01\x02\x03\x04", 8);  // a record header, then too few bytes
    out.write(half.data(), static_cast<std::streamsize>(half.size()));
  }
  InsertLogReplay summary;
  std::vector<LoggedBatch> all = ReplayAll(log_dir_, 0, &summary);
  EXPECT_EQ(all.size(), 2u);
  EXPECT_EQ(summary.torn_tail_bytes, 17u);
  EXPECT_EQ(std::filesystem::file_size(path), intact);  // cut, so the next start reads it clean
  EXPECT_EQ(ReplayAll(log_dir_, 0).size(), 2u);
}

TEST_F(InsertLogTest, CorruptionBeforeTheNewestSegmentIsRefusedNamingTheFile) {
  {
    auto log = InsertLog::Open(log_dir_, 1);
    ASSERT_TRUE(log.ok());
    ASSERT_TRUE((*log)->Append(Batch("a", 1, 2)).ok());
    ASSERT_TRUE((*log)->Append(Batch("a", 2, 2)).ok());
    ASSERT_TRUE((*log)->Rotate().ok());
    ASSERT_TRUE((*log)->Append(Batch("a", 3, 2)).ok());
    ASSERT_TRUE((*log)->Sync().ok());
  }
  const std::string old = InsertLogSegmentPath(log_dir_, 1);
  {
    std::fstream f(old, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(20);  // inside the first record's payload
    f.put('\xff');
  }
  auto r = ReplayInsertLog(log_dir_, 0, [](LoggedBatch&&) { return OkStatus(); });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("inserts-1.spirlwal"), std::string::npos)
      << r.status().ToString();
}

TEST_F(InsertLogTest, AVisitorErrorStopsTheReplay) {
  auto log = InsertLog::Open(log_dir_, 1);
  ASSERT_TRUE(log.ok());
  ASSERT_TRUE((*log)->Append(Batch("a", 1, 1)).ok());
  ASSERT_TRUE((*log)->Append(Batch("a", 2, 1)).ok());
  ASSERT_TRUE((*log)->Sync().ok());
  int seen = 0;
  auto r = ReplayInsertLog(log_dir_, 0, [&](LoggedBatch&&) {
    ++seen;
    return DataLossError("wrong size");
  });
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(seen, 1);
}

}  // namespace
}  // namespace spirl::replay
