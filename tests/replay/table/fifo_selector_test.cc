#include "replay/table/fifo_selector.h"

#include <gtest/gtest.h>

#include "common/nn/random.h"

namespace spirl::replay {
namespace {

TEST(FifoSelectorTest, SelectsKeysInInsertionOrder) {
  FifoSelector selector;
  for (Key key : {5, 3, 9, 1}) ASSERT_TRUE(selector.Insert(key, 1.0).ok());
  nn::Rng rng(0);
  for (Key expected : {5, 3, 9, 1}) {
    const KeyWithProbability chosen = selector.Sample(&rng);
    EXPECT_EQ(chosen.key, expected);
    EXPECT_DOUBLE_EQ(chosen.probability, 1.0);
    ASSERT_TRUE(selector.Delete(chosen.key).ok());
  }
  EXPECT_EQ(selector.size(), 0);
}

TEST(FifoSelectorTest, DeletingAMiddleKeyKeepsTheOrderOfTheRest) {
  FifoSelector selector;
  for (Key key = 1; key <= 4; ++key) ASSERT_TRUE(selector.Insert(key, 1.0).ok());
  ASSERT_TRUE(selector.Delete(2).ok());
  ASSERT_TRUE(selector.Delete(1).ok());
  nn::Rng rng(0);
  EXPECT_EQ(selector.Sample(&rng).key, 3u);
  ASSERT_TRUE(selector.Delete(3).ok());
  EXPECT_EQ(selector.Sample(&rng).key, 4u);
}

TEST(FifoSelectorTest, PrioritiesDoNotChangeTheOrder) {
  FifoSelector selector;
  ASSERT_TRUE(selector.Insert(1, 0.0).ok());
  ASSERT_TRUE(selector.Insert(2, 100.0).ok());
  ASSERT_TRUE(selector.Update(1, 0.0).ok());
  ASSERT_TRUE(selector.Update(2, 1000.0).ok());
  nn::Rng rng(0);
  EXPECT_EQ(selector.Sample(&rng).key, 1u);
}

TEST(FifoSelectorTest, AReinsertedKeyBecomesTheNewest) {
  FifoSelector selector;
  ASSERT_TRUE(selector.Insert(1, 1.0).ok());
  ASSERT_TRUE(selector.Insert(2, 1.0).ok());
  ASSERT_TRUE(selector.Delete(1).ok());
  ASSERT_TRUE(selector.Insert(1, 1.0).ok());
  nn::Rng rng(0);
  EXPECT_EQ(selector.Sample(&rng).key, 2u);
}

TEST(FifoSelectorTest, RejectsDuplicateAndUnknownKeys) {
  FifoSelector selector;
  ASSERT_TRUE(selector.Insert(1, 1.0).ok());
  EXPECT_EQ(selector.Insert(1, 1.0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(selector.Delete(2).code(), StatusCode::kNotFound);
  EXPECT_EQ(selector.Update(2, 1.0).code(), StatusCode::kNotFound);
  EXPECT_EQ(selector.Insert(3, -1.0).code(), StatusCode::kInvalidArgument);
  selector.Clear();
  EXPECT_EQ(selector.size(), 0);
}

}  // namespace
}  // namespace spirl::replay
