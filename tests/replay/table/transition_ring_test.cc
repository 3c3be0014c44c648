// TransitionRing, the in-process trainer's replay: FIFO overwrite, uniform sampling, and
// n-step batches checked against sums written out by hand.

#include "replay/table/transition_ring.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace spirl::replay {
namespace {

// Transition t: obs = (t), action = (-t), reward r[t], next_obs = (t + 1), done d[t].
TransitionRing Ring(const std::vector<float>& rewards, const std::vector<bool>& done,
                    int64_t capacity) {
  TransitionRing ring(capacity, 1, 1);
  for (size_t t = 0; t < rewards.size(); ++t) {
    const float obs = static_cast<float>(t), next = obs + 1, action = -obs;
    ring.Insert({&obs, 1}, {&action, 1}, rewards[t], {&next, 1}, done[t]);
  }
  return ring;
}

TEST(TransitionRingTest, SamplesOnlyTheNewestCapacityTransitionsWhole) {
  TransitionRing ring = Ring({0, 1, 2, 3, 4, 5}, {false, false, false, false, false, true}, 4);
  EXPECT_EQ(ring.size(), 4);
  EXPECT_EQ(ring.inserted(), 6);
  nn::Rng rng(3);
  const TransitionBatch b = ring.Sample(200, &rng);
  std::vector<int> seen(6, 0);
  for (int i = 0; i < b.size(); ++i) {
    const int t = static_cast<int>(b.obs(0, i));
    ASSERT_GE(t, 2) << "an overwritten transition was sampled";
    ++seen[t];
    EXPECT_EQ(b.action(0, i), -b.obs(0, i));
    EXPECT_EQ(b.reward(0, i), static_cast<float>(t));
    EXPECT_EQ(b.next_obs(0, i), b.obs(0, i) + 1);
    EXPECT_EQ(b.done(0, i), t == 5 ? 1.0f : 0.0f);
  }
  for (int t = 2; t < 6; ++t) EXPECT_GT(seen[t], 20) << t;  // ~50 each of 200
  EXPECT_EQ(b.discount.size(), 0);                          // one step: the agent's gamma
}

TEST(TransitionRingTest, NStepBatchesSumTheFollowingRewardsUpToADoneOrTheNewest) {
  // Episode A = transitions 0-2 (done at 2), episode B = 3-5 (5 is the newest, not done).
  const std::vector<float> r = {1, 2, 4, 8, 16, 32};
  TransitionRing ring = Ring(r, {false, false, true, false, false, false}, 100);
  const float g = 0.5f;
  struct Expected {
    float reward, next_obs, done, discount;
  };
  const std::vector<Expected> three_step = {{1 + g * 2 + g * g * 4, 3, 1, g * g * g},  // 0, 1, 2
                                            {2 + g * 4, 3, 1, g * g},  // 1, 2: stops after the done
                                            {4, 3, 1, g},              // 2 alone
                                            {8 + g * 16 + g * g * 32, 6, 0, g * g * g},
                                            {16 + g * 32, 6, 0, g * g},  // stops at the newest
                                            {32, 6, 0, g}};
  nn::Rng rng(7);
  const TransitionBatch b = ring.SampleNStep(300, 3, g, &rng);
  std::vector<bool> seen(6, false);
  for (int i = 0; i < b.size(); ++i) {
    const int t = static_cast<int>(b.obs(0, i));
    seen[t] = true;
    EXPECT_FLOAT_EQ(b.reward(0, i), three_step[t].reward) << t;
    EXPECT_EQ(b.next_obs(0, i), three_step[t].next_obs) << t;
    EXPECT_EQ(b.done(0, i), three_step[t].done) << t;
    EXPECT_FLOAT_EQ(b.discount(0, i), three_step[t].discount) << t;
    EXPECT_EQ(b.action(0, i), -b.obs(0, i));  // the first transition's action
  }
  for (int t = 0; t < 6; ++t) EXPECT_TRUE(seen[t]) << t;
}

TEST(TransitionRingTest, OneStepNStepBatchIsTheSampleWithTheDiscountSpelledOut) {
  TransitionRing ring = Ring({1, 2, 3, 4}, {false, true, false, false}, 3);
  nn::Rng a(11), b(11);
  const TransitionBatch plain = ring.Sample(64, &a);
  const TransitionBatch one = ring.SampleNStep(64, 1, 0.9f, &b);
  EXPECT_EQ(plain.obs, one.obs);
  EXPECT_EQ(plain.reward, one.reward);
  EXPECT_EQ(plain.next_obs, one.next_obs);
  EXPECT_EQ(plain.done, one.done);
  EXPECT_TRUE((one.discount.array() == 0.9f).all());
}

TEST(TransitionRingTest, NStepSumsFollowInsertionOrderAcrossTheRingsWrap) {
  // Capacity 4, 6 inserted: slots hold 4, 5, 2, 3; transition 3 (slot 3) continues with 4
  // (slot 0).
  TransitionRing ring = Ring({1, 1, 1, 1, 10, 100}, {false, false, false, false, false, false}, 4);
  nn::Rng rng(5);
  const TransitionBatch b = ring.SampleNStep(200, 2, 1.0f, &rng);
  bool saw_three = false;
  for (int i = 0; i < b.size(); ++i) {
    if (b.obs(0, i) != 3.0f) continue;
    saw_three = true;
    EXPECT_EQ(b.reward(0, i), 11.0f);
    EXPECT_EQ(b.next_obs(0, i), 5.0f);
  }
  EXPECT_TRUE(saw_three);
}

}  // namespace
}  // namespace spirl::replay
