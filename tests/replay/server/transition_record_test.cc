// Transition records (one replay item's payload): encode / decode round trips, batch rows
// into a sample batch, and truncated or mismatched records refused.

#include "replay/server/transition_record.h"

#include <gtest/gtest.h>

#include "tests/replay/server/insert_batches.h"

namespace spirl::replay {
namespace {

TEST(TransitionRecordTest, EncodeThenDecodeGivesTheSameTransition) {
  Transition t;
  t.policy_version = 42;
  t.env_steps = 10;
  t.reward = -1.25f;
  t.done = 1.0f;
  t.obs = {1, 2, 3};
  t.action = {0.5f, -0.5f};
  t.next_obs = {4, 5, 6};
  const std::string bytes = EncodeTransition(t);
  EXPECT_EQ(bytes.size(), TransitionRecordBytes(3, 2));
  auto decoded = DecodeTransition(bytes);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->policy_version, 42u);
  EXPECT_EQ(decoded->env_steps, 10u);
  EXPECT_EQ(decoded->reward, -1.25f);
  EXPECT_EQ(decoded->done, 1.0f);
  EXPECT_EQ(decoded->obs, t.obs);
  EXPECT_EQ(decoded->action, t.action);
  EXPECT_EQ(decoded->next_obs, t.next_obs);
}

TEST(TransitionRecordTest, BatchRowsRoundTripIntoASampleBatch) {
  const proto::EnvSpec spec = TestSpec(4, 3);
  const proto::InsertBatch batch = TestBatch(spec, 3);
  proto::SampleBatch out;
  out.mutable_obs()->Resize(2 * 4, 0);
  out.mutable_next_obs()->Resize(2 * 4, 0);
  out.mutable_action()->Resize(2 * 3, 0);
  out.mutable_reward()->Resize(2, 0);
  out.mutable_done()->Resize(2, 0);
  std::string record;
  EncodeTransitionFromBatch(batch, 2, spec, &record);  // row 2 of the insert -> row 0
  ASSERT_TRUE(DecodeTransitionInto(record, spec, 0, &out).ok());
  EncodeTransitionFromBatch(batch, 1, spec, &record);  // row 1 -> row 1
  ASSERT_TRUE(DecodeTransitionInto(record, spec, 1, &out).ok());
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(out.obs(j), batch.obs(2 * 4 + j));
    EXPECT_EQ(out.next_obs(4 + j), batch.next_obs(4 + j));
  }
  for (int j = 0; j < 3; ++j) EXPECT_EQ(out.action(3 + j), batch.action(3 + j));
  EXPECT_EQ(out.reward(0), 4.0f);
  EXPECT_EQ(out.done(1), 1.0f);
  ASSERT_EQ(out.policy_version_size(), 2);
  EXPECT_EQ(out.policy_version(0), 9u);
  EXPECT_EQ(out.policy_version(1), 8u);
}

TEST(TransitionRecordTest, TruncatedOrMismatchedRecordsAreDataLoss) {
  const std::string bytes = EncodeTransition({1, 1, 0, 0, {1, 2}, {3}, {4, 5}});
  EXPECT_EQ(DecodeTransition(bytes.substr(0, 10)).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(DecodeTransition(bytes.substr(0, bytes.size() - 1)).status().code(),
            StatusCode::kDataLoss);
  proto::SampleBatch out;
  EXPECT_EQ(DecodeTransitionInto(bytes, TestSpec(3, 1), 0, &out).code(), StatusCode::kDataLoss);
}

}  // namespace
}  // namespace spirl::replay
