#include "replay/table/sum_tree.h"

#include <gtest/gtest.h>

#include "common/nn/random.h"

namespace spirl::replay {
namespace {

TEST(SumTreeTest, TotalIsTheSumOfLeavesAfterPushSetAndPop) {
  SumTree tree(4);
  tree.PushBack(1.0);
  tree.PushBack(2.0);
  tree.PushBack(3.0);
  EXPECT_EQ(tree.size(), 3);
  EXPECT_DOUBLE_EQ(tree.total(), 6.0);
  tree.Set(1, 10.0);
  EXPECT_DOUBLE_EQ(tree.total(), 14.0);
  EXPECT_DOUBLE_EQ(tree.Get(1), 10.0);
  tree.PopBack();
  EXPECT_EQ(tree.size(), 2);
  EXPECT_DOUBLE_EQ(tree.total(), 11.0);
  tree.Clear();
  EXPECT_EQ(tree.size(), 0);
  EXPECT_DOUBLE_EQ(tree.total(), 0.0);
}

TEST(SumTreeTest, FindReturnsTheLeafWhosePrefixIntervalHoldsU) {
  SumTree tree(8);
  for (double v : {1.0, 0.0, 2.0, 0.5}) tree.PushBack(v);  // prefixes 0, 1, 1, 3, 3.5
  EXPECT_EQ(tree.Find(0.0), 0);
  EXPECT_EQ(tree.Find(0.999), 0);
  EXPECT_EQ(tree.Find(1.0), 2);  // leaf 1 has no mass and is skipped
  EXPECT_EQ(tree.Find(2.999), 2);
  EXPECT_EQ(tree.Find(3.0), 3);
  EXPECT_EQ(tree.Find(3.49), 3);
}

TEST(SumTreeTest, FindNeverReturnsAZeroLeafEvenWhenUOvershoots) {
  SumTree tree(8);
  for (double v : {0.0, 1.0, 1.0, 0.0, 0.0}) tree.PushBack(v);
  EXPECT_EQ(tree.Find(-1.0), 1);
  EXPECT_EQ(tree.Find(2.0), 2);   // exactly the total
  EXPECT_EQ(tree.Find(50.0), 2);  // far past it
}

TEST(SumTreeTest, GrowingPastTheInitialCapacityKeepsEveryLeaf) {
  SumTree tree(2);
  for (int i = 0; i < 100; ++i) tree.PushBack(i);
  EXPECT_EQ(tree.size(), 100);
  EXPECT_DOUBLE_EQ(tree.total(), 4950.0);
  for (int i = 0; i < 100; ++i) EXPECT_DOUBLE_EQ(tree.Get(i), i);
  // Leaf i covers [i(i-1)/2, i(i+1)/2).
  EXPECT_EQ(tree.Find(45.0), 10);
  EXPECT_EQ(tree.Find(44.9), 9);
}

TEST(SumTreeTest, ManyUpdatesLeaveNoRoundingDrift) {
  SumTree tree(64);
  for (int i = 0; i < 64; ++i) tree.PushBack(0.0);
  nn::Rng rng(5);
  for (int step = 0; step < 200000; ++step) {
    tree.Set(static_cast<int64_t>(rng.NextU64() % 64), rng.Uniform01() * 1e6);
  }
  for (int i = 0; i < 64; ++i) tree.Set(i, 0.0);
  tree.Set(17, 0.1);
  // A tree maintained by adding deltas would be off by rounding residue here.
  EXPECT_EQ(tree.total(), 0.1);
  EXPECT_EQ(tree.Find(0.05), 17);
}

}  // namespace
}  // namespace spirl::replay
