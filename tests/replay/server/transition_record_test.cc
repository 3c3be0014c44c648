// Transition records (one replay item's payload) and the InsertBatch checks the replay
// server runs before storing anything.

#include "replay/server/transition_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "replay/server/insert_validation.h"

namespace spirl::replay {
namespace {

proto::EnvSpec Spec(uint32_t obs, uint32_t act) {
  proto::EnvSpec s;
  s.set_obs_dim(obs);
  s.set_action_dim(act);
  s.set_horizon(10);
  return s;
}

proto::InsertBatch Batch(const proto::EnvSpec& spec, uint32_t count) {
  proto::InsertBatch b;
  b.set_client_id("actor-0");
  b.set_sequence(1);
  b.set_count(count);
  for (uint32_t i = 0; i < count; ++i) {
    for (uint32_t j = 0; j < spec.obs_dim(); ++j) {
      b.add_obs(static_cast<float>(100 * i + j));
      b.add_next_obs(static_cast<float>(100 * i + j) + 0.5f);
    }
    for (uint32_t j = 0; j < spec.action_dim(); ++j) b.add_action(-static_cast<float>(10 * i + j));
    b.add_reward(static_cast<float>(i) * 2.0f);
    b.add_done(i % 2 == 1 ? 1.0f : 0.0f);
    b.add_env_steps(10 + i);
    b.add_policy_version(7 + i);
  }
  return b;
}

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
  const proto::EnvSpec spec = Spec(4, 3);
  const proto::InsertBatch batch = Batch(spec, 3);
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
  EXPECT_EQ(DecodeTransitionInto(bytes, Spec(3, 1), 0, &out).code(), StatusCode::kDataLoss);
}

TEST(InsertValidationTest, AWellFormedBatchPasses) {
  const proto::EnvSpec spec = Spec(30, 10);
  const InsertCheck check = ValidateInsertBatch(Batch(spec, 5), spec);
  EXPECT_TRUE(check.ok) << check.message;
}

TEST(InsertValidationTest, ArraysDisagreeingWithCountAndSpecAreBadShape) {
  const proto::EnvSpec spec = Spec(4, 2);
  proto::InsertBatch b = Batch(spec, 2);
  b.mutable_obs()->RemoveLast();
  InsertCheck check = ValidateInsertBatch(b, spec);
  EXPECT_FALSE(check.ok);
  EXPECT_EQ(check.reason, "bad_shape");
  EXPECT_NE(check.message.find("obs has 7"), std::string::npos) << check.message;

  b = Batch(spec, 2);
  b.add_policy_version(1);
  check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "bad_shape");
  EXPECT_NE(check.message.find("policy_version"), std::string::npos) << check.message;

  b = Batch(spec, 2);
  b.set_count(0);
  EXPECT_EQ(ValidateInsertBatch(b, spec).reason, "bad_shape");
  EXPECT_EQ(ValidateInsertBatch(Batch(spec, 2), Spec(5, 2)).reason, "bad_shape");
}

TEST(InsertValidationTest, NanOrInfinityAnywhereIsNotFinite) {
  const proto::EnvSpec spec = Spec(4, 2);
  proto::InsertBatch b = Batch(spec, 3);
  b.set_next_obs(9, std::numeric_limits<float>::quiet_NaN());
  InsertCheck check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "not_finite");
  EXPECT_NE(check.message.find("next_obs[9]"), std::string::npos) << check.message;

  b = Batch(spec, 3);
  b.set_reward(2, std::numeric_limits<float>::infinity());
  check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "not_finite");
  EXPECT_NE(check.message.find("reward[2]"), std::string::npos) << check.message;

  b = Batch(spec, 3);
  b.set_action(0, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(ValidateInsertBatch(b, spec).reason, "not_finite");
}

}  // namespace
}  // namespace spirl::replay
