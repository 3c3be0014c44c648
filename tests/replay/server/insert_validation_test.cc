// The InsertBatch checks the replay server runs before storing anything: shapes against
// the count and the env spec, and finite values everywhere.

#include "replay/server/insert_validation.h"

#include <gtest/gtest.h>

#include <limits>

#include "tests/replay/server/insert_batches.h"

namespace spirl::replay {
namespace {

TEST(InsertValidationTest, AWellFormedBatchPasses) {
  const proto::EnvSpec spec = TestSpec(30, 10);
  const InsertCheck check = ValidateInsertBatch(TestBatch(spec, 5), spec);
  EXPECT_TRUE(check.ok) << check.message;
}

TEST(InsertValidationTest, ArraysDisagreeingWithCountAndSpecAreBadShape) {
  const proto::EnvSpec spec = TestSpec(4, 2);
  proto::InsertBatch b = TestBatch(spec, 2);
  b.mutable_obs()->RemoveLast();
  InsertCheck check = ValidateInsertBatch(b, spec);
  EXPECT_FALSE(check.ok);
  EXPECT_EQ(check.reason, "bad_shape");
  EXPECT_NE(check.message.find("obs has 7"), std::string::npos) << check.message;

  b = TestBatch(spec, 2);
  b.add_policy_version(1);
  check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "bad_shape");
  EXPECT_NE(check.message.find("policy_version"), std::string::npos) << check.message;

  b = TestBatch(spec, 2);
  b.set_count(0);
  EXPECT_EQ(ValidateInsertBatch(b, spec).reason, "bad_shape");
  EXPECT_EQ(ValidateInsertBatch(TestBatch(spec, 2), TestSpec(5, 2)).reason, "bad_shape");
}

TEST(InsertValidationTest, NanOrInfinityAnywhereIsNotFinite) {
  const proto::EnvSpec spec = TestSpec(4, 2);
  proto::InsertBatch b = TestBatch(spec, 3);
  b.set_next_obs(9, std::numeric_limits<float>::quiet_NaN());
  InsertCheck check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "not_finite");
  EXPECT_NE(check.message.find("next_obs[9]"), std::string::npos) << check.message;

  b = TestBatch(spec, 3);
  b.set_reward(2, std::numeric_limits<float>::infinity());
  check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "not_finite");
  EXPECT_NE(check.message.find("reward[2]"), std::string::npos) << check.message;

  b = TestBatch(spec, 3);
  b.set_action(0, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(ValidateInsertBatch(b, spec).reason, "not_finite");
}

TEST(InsertValidationTest, DiscountsAreNoneOrOnePerTransitionEachInZeroToOne) {
  const proto::EnvSpec spec = TestSpec(4, 2);
  proto::InsertBatch b = TestBatch(spec, 3);
  EXPECT_TRUE(ValidateInsertBatch(b, spec).ok);  // none: one-step transitions
  for (float d : {0.99f, 0.5f, 1.0f}) b.add_discount(d);
  EXPECT_TRUE(ValidateInsertBatch(b, spec).ok) << ValidateInsertBatch(b, spec).message;

  b.mutable_discount()->RemoveLast();
  InsertCheck check = ValidateInsertBatch(b, spec);
  EXPECT_EQ(check.reason, "bad_shape");
  EXPECT_NE(check.message.find("discount has 2"), std::string::npos) << check.message;

  for (float bad : {0.0f, -0.1f, 1.01f}) {
    b = TestBatch(spec, 3);
    for (float d : {0.9f, bad, 0.9f}) b.add_discount(d);
    check = ValidateInsertBatch(b, spec);
    EXPECT_EQ(check.reason, "bad_value") << bad;
    EXPECT_NE(check.message.find("discount[1]"), std::string::npos) << check.message;
  }
  b = TestBatch(spec, 3);
  for (float d : {0.9f, 0.9f, std::numeric_limits<float>::quiet_NaN()}) b.add_discount(d);
  EXPECT_EQ(ValidateInsertBatch(b, spec).reason, "not_finite");
}

}  // namespace
}  // namespace spirl::replay
