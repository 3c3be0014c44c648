// Transition records (one replay item's payload): encode / decode round trips, batch rows
// into a sample batch, and truncated or mismatched records refused.

#include "replay/server/transition_record.h"

#include <gtest/gtest.h>

#include <limits>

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
  float discount = -1.0f;
  ASSERT_TRUE(DecodeTransitionInto(record, spec, 0, &out, &discount).ok());
  EXPECT_EQ(discount, 0.0f);                           // a one-step insert
  EncodeTransitionFromBatch(batch, 1, spec, &record);  // row 1 -> row 1
  ASSERT_TRUE(DecodeTransitionInto(record, spec, 1, &out, &discount).ok());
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
  float discount = 0.0f;
  EXPECT_EQ(DecodeTransitionInto(bytes, TestSpec(3, 1), 0, &out, &discount).code(),
            StatusCode::kDataLoss);
  // A trailing discount must be one: in (0, 1].
  for (float bad : {0.0f, -0.5f, 1.5f, std::numeric_limits<float>::quiet_NaN()}) {
    std::string with = bytes;
    with.append(reinterpret_cast<const char*>(&bad), 4);
    EXPECT_EQ(DecodeTransition(with).status().code(), StatusCode::kDataLoss) << bad;
  }
  EXPECT_EQ(DecodeTransition(bytes + "xy").status().code(), StatusCode::kDataLoss);
}

// A k-step transition's record is the one-step record plus its discount; a one-step record
// stays the first format byte for byte, so stored replays of earlier versions still load.
TEST(TransitionRecordTest, ADiscountTrailsTheRecordAndOneStepRecordsKeepTheirBytes) {
  Transition t{7, 10, 2.5f, 0.0f, {1, 2}, {3}, {4, 5}};
  const std::string one_step = EncodeTransition(t);
  EXPECT_EQ(one_step.size(), TransitionRecordBytes(2, 1));
  t.discount = 0.729f;
  const std::string k_step = EncodeTransition(t);
  ASSERT_EQ(k_step.size(), one_step.size() + 4);
  EXPECT_EQ(k_step.substr(0, one_step.size()), one_step);
  EXPECT_TRUE(IsTransitionRecordSize(k_step.size(), 2, 1));
  EXPECT_FALSE(IsTransitionRecordSize(k_step.size() + 4, 2, 1));
  auto decoded = DecodeTransition(k_step);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->discount, 0.729f);
  EXPECT_EQ(decoded->next_obs, t.next_obs);
  EXPECT_EQ(DecodeTransition(one_step)->discount, 0.0f);

  // From an insert batch with discounts, into a sample batch's row.
  const proto::EnvSpec spec = TestSpec(4, 3);
  proto::InsertBatch batch = TestBatch(spec, 2);
  batch.add_discount(0.9f);
  batch.add_discount(0.81f);
  std::string record;
  EncodeTransitionFromBatch(batch, 1, spec, &record);
  EXPECT_EQ(record.size(), TransitionRecordBytes(4, 3) + 4);
  proto::SampleBatch out;
  out.mutable_obs()->Resize(4, 0);
  out.mutable_next_obs()->Resize(4, 0);
  out.mutable_action()->Resize(3, 0);
  out.mutable_reward()->Resize(1, 0);
  out.mutable_done()->Resize(1, 0);
  float discount = 0.0f;
  ASSERT_TRUE(DecodeTransitionInto(record, spec, 0, &out, &discount).ok());
  EXPECT_EQ(discount, 0.81f);
  EXPECT_EQ(out.reward(0), 2.0f);
}

}  // namespace
}  // namespace spirl::replay
