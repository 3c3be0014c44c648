// The replay checkpoint file: a round trip keeps items, sequences and counters; a corrupt,
// truncated or foreign file is refused naming the file; a missing one is a fresh start.

#include "replay/server/replay_checkpoint.h"

#include <gtest/gtest.h>

#include "common/io/atomic_file.h"
#include "common/io/crc32c.h"
#include "common/io/little_endian.h"
#include "common/io/temp_dir.h"

namespace spirl::replay {
namespace {

ReplayCheckpoint Sample() {
  ReplayCheckpoint c;
  for (Key k = 3; k <= 5; ++k) {
    c.table.items.push_back({k, std::make_shared<const std::string>("payload-" + std::to_string(k)),
                             0.5 * static_cast<double>(k), static_cast<int64_t>(k) - 3});
  }
  c.table.next_key = 6;
  c.table.inserts = 5;
  c.table.evictions = 2;
  c.table.samples = 17;
  c.table.updates = 1;
  c.last_sequence = {{"actor-0", 12}, {"actor-1", 3}};
  proto::EnvSpec env;
  env.set_obs_dim(30);
  env.set_action_dim(10);
  env.set_horizon(10);
  c.env = env;
  c.inserted_transitions = 5;
  c.inserted_env_steps = 50;
  c.duplicates_dropped = 4;
  c.max_priority = 2.5;
  return c;
}

TEST(ReplayCheckpointFormatTest, RoundTripKeepsItemsSequencesAndCounters) {
  auto decoded = DecodeReplayCheckpoint(EncodeReplayCheckpoint(Sample()));
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  const ReplayCheckpoint& c = *decoded;
  ASSERT_EQ(c.table.items.size(), 3u);
  EXPECT_EQ(c.table.items[1].key, 4u);
  EXPECT_EQ(*c.table.items[1].payload, "payload-4");
  EXPECT_EQ(c.table.items[2].priority, 2.5);
  EXPECT_EQ(c.table.items[2].times_sampled, 2);
  EXPECT_EQ(c.table.next_key, 6u);
  EXPECT_EQ(c.table.inserts, 5);
  EXPECT_EQ(c.table.evictions, 2);
  EXPECT_EQ(c.table.samples, 17);
  EXPECT_EQ(c.table.updates, 1);
  EXPECT_EQ(c.last_sequence.at("actor-0"), 12u);
  EXPECT_EQ(c.last_sequence.at("actor-1"), 3u);
  ASSERT_TRUE(c.env.has_value());
  EXPECT_EQ(c.env->obs_dim(), 30u);
  EXPECT_EQ(c.env->horizon(), 10u);
  EXPECT_EQ(c.inserted_env_steps, 50u);
  EXPECT_EQ(c.duplicates_dropped, 4u);
  EXPECT_EQ(c.max_priority, 2.5);
}

TEST(ReplayCheckpointFormatTest, AnUnfixedEnvSpecStaysUnset) {
  ReplayCheckpoint c;
  auto decoded = DecodeReplayCheckpoint(EncodeReplayCheckpoint(c));
  ASSERT_TRUE(decoded.ok());
  EXPECT_FALSE(decoded->env.has_value());
  EXPECT_TRUE(decoded->table.items.empty());
}

TEST(ReplayCheckpointFormatTest, EveryFlippedByteOrTruncationIsDataLoss) {
  const std::string bytes = EncodeReplayCheckpoint(Sample());
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::string bad = bytes;
    bad[i] ^= 0x20;
    EXPECT_EQ(DecodeReplayCheckpoint(bad).status().code(), StatusCode::kDataLoss) << "byte " << i;
  }
  for (size_t n : {size_t{0}, size_t{7}, size_t{23}, bytes.size() / 2, bytes.size() - 1}) {
    EXPECT_EQ(DecodeReplayCheckpoint(bytes.substr(0, n)).status().code(), StatusCode::kDataLoss)
        << n;
  }
}

TEST(ReplayCheckpointFormatTest, ReadingNamesTheFileAndAMissingFileIsAFreshStart) {
  auto dir = io::TempDirectory::Create("spirl_replay_ckpt_");
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("checkpoint.spirlrb");
  auto missing = ReadReplayCheckpoint(path);
  ASSERT_TRUE(missing.ok()) << missing.status().ToString();
  EXPECT_FALSE(missing->has_value());

  ASSERT_TRUE(WriteReplayCheckpoint(path, Sample()).ok());
  auto read = ReadReplayCheckpoint(path);
  ASSERT_TRUE(read.ok() && read->has_value());
  EXPECT_EQ((*read)->table.items.size(), 3u);

  ASSERT_TRUE(io::WriteFileAtomically(path, "not a checkpoint at all, just some text").ok());
  auto bad = ReadReplayCheckpoint(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(bad.status().message().find(path), std::string::npos) << bad.status().ToString();
}

TEST(ReplayCheckpointFormatTest, KeepsTheLogSegmentAndStillReadsVersionOneFiles) {
  ReplayCheckpoint c = Sample();
  c.log_segment = 7;
  const std::string v2 = EncodeReplayCheckpoint(c);
  auto decoded = DecodeReplayCheckpoint(v2);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->log_segment, 7u);
  // A version-1 file, as the builds before the insert log wrote it: the same body without
  // the trailing log_segment, version 1 in the header.
  std::string body = v2.substr(24, v2.size() - 24 - 8);
  std::string v1(kReplayCheckpointMagic, 8);
  io::AppendUint32LE(&v1, 1);
  io::AppendUint32LE(&v1, io::Crc32c(body));
  io::AppendUint64LE(&v1, body.size());
  v1 += body;
  auto old = DecodeReplayCheckpoint(v1);
  ASSERT_TRUE(old.ok()) << old.status().ToString();
  EXPECT_EQ(old->log_segment, 0u);
  EXPECT_EQ(old->table.items.size(), 3u);
  EXPECT_EQ(old->last_sequence.at("actor-0"), 12u);
  // A version-2 header on a version-1 body is refused, not misread.
  std::string wrong = v1;
  wrong[8] = 2;
  EXPECT_FALSE(DecodeReplayCheckpoint(wrong).ok());
}

}  // namespace
}  // namespace spirl::replay
