// The scripted kitchen policy: it completes each subtask alone from the default scene, all
// four in the target order (earning the ordered rewards), and its random plans.
#include "collect/kitchen/kitchen_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace spirl::collect {
namespace {

using envs::kitchen::Subtask;

struct Rollout {
  float reward = 0;
  int steps = 0;
};

Rollout RunScript(envs::KitchenEnv& env, KitchenScriptedPolicy& policy, uint64_t seed,
                  int max_steps) {
  std::vector<float> obs(env.observation_spec().dim);
  env.Reset(seed, obs);
  std::mt19937_64 rng(seed + 1);
  Rollout out;
  while (out.steps < max_steps && !policy.finished() && !env.done()) {
    float action[4];
    policy.Act(env, rng, action);
    out.reward += env.Step(action, obs).reward;
    ++out.steps;
  }
  policy.EndEpisode(env);
  return out;
}

class KitchenPolicySubtaskTest : public ::testing::TestWithParam<Subtask> {};

TEST_P(KitchenPolicySubtaskTest, CompletesTheSubtaskAloneFromTheDefaultScene) {
  const Subtask subtask = GetParam();
  for (double noise : {0.0, 0.1}) {
    for (uint64_t seed : {1u, 2u, 3u}) {
      envs::KitchenEnvOptions options;
      options.tasks = {subtask};
      auto env = envs::KitchenEnv::Create(options).value();
      KitchenPolicyOptions policy_options;
      policy_options.action_noise = noise;
      KitchenScriptedPolicy policy({subtask}, policy_options);
      const Rollout r = RunScript(*env, policy, seed, 200);
      SCOPED_TRACE(std::string(envs::kitchen::SubtaskName(subtask)) + " noise " +
                   std::to_string(noise) + " seed " + std::to_string(seed));
      EXPECT_TRUE(env->AtGoal(subtask));
      EXPECT_EQ(r.reward, 1.0f);
      EXPECT_EQ(policy.counts().attempted[static_cast<int>(subtask)], 1);
      EXPECT_EQ(policy.counts().succeeded[static_cast<int>(subtask)], 1);
      EXPECT_LT(r.steps, 120);
      // Nothing else was disturbed into its goal.
      for (Subtask other : envs::kitchen::kAllSubtasks) {
        if (other != subtask) {
          EXPECT_FALSE(env->AtGoal(other)) << envs::kitchen::SubtaskName(other);
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(EachSubtask, KitchenPolicySubtaskTest,
                         ::testing::ValuesIn(envs::kitchen::kAllSubtasks),
                         [](const ::testing::TestParamInfo<Subtask>& info) {
                           std::string name = envs::kitchen::SubtaskName(info.param);
                           name.erase(std::remove(name.begin(), name.end(), '_'), name.end());
                           return name;
                         });

TEST(KitchenPolicyTest, CompletesAllFourInTheTargetOrderForTheOrderedRewards) {
  auto env = envs::KitchenEnv::Create().value();  // the target task
  KitchenPolicyOptions options;
  options.action_noise = 0.0;
  KitchenScriptedPolicy policy(
      {envs::kitchen::kAllSubtasks.begin(), envs::kitchen::kAllSubtasks.end()}, options);
  const Rollout r = RunScript(*env, policy, 4, 280);
  EXPECT_EQ(r.reward, 4.0f);
  EXPECT_EQ(env->subtasks_completed(), 4);
  EXPECT_TRUE(env->done());
  EXPECT_LT(r.steps, 280);
  for (Subtask s : envs::kitchen::kAllSubtasks) {
    EXPECT_EQ(policy.counts().succeeded[static_cast<int>(s)], 1) << envs::kitchen::SubtaskName(s);
  }
}

TEST(KitchenPolicyTest, RandomPlansHoldDistinctSubtasksWithinTheSizeRange) {
  std::mt19937_64 rng(3);
  std::vector<int> sizes(5, 0);
  std::vector<int> firsts(4, 0);
  for (int k = 0; k < 400; ++k) {
    const std::vector<Subtask> plan = KitchenScriptedPolicy::RandomPlan(2, 4, rng);
    ASSERT_GE(plan.size(), 2u);
    ASSERT_LE(plan.size(), 4u);
    ++sizes[plan.size()];
    ++firsts[static_cast<int>(plan[0])];
    std::vector<Subtask> sorted = plan;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "repeated";
  }
  for (int n = 2; n <= 4; ++n) EXPECT_GT(sizes[n], 80) << "plans of " << n;
  for (int i = 0; i < 4; ++i) EXPECT_GT(firsts[i], 60) << "subtask " << i << " first";
}

TEST(KitchenPolicyTest, LongestTargetRunCountsConsecutiveSubtasksInTheTargetOrder) {
  using S = Subtask;
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun({}), 0);
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun({S::kKettle}), 1);
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun(
                {S::kLightSwitch, S::kBurnerKnob, S::kKettle, S::kMicrowave}),
            1);
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun({S::kLightSwitch, S::kMicrowave, S::kKettle}),
            2);
  // Subtasks of the target order with one left out between them do not follow each other.
  EXPECT_EQ(
      KitchenScriptedPolicy::LongestTargetRun({S::kMicrowave, S::kBurnerKnob, S::kLightSwitch}), 2);
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun(
                {S::kLightSwitch, S::kKettle, S::kBurnerKnob, S::kMicrowave}),
            2);
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun(
                {S::kKettle, S::kBurnerKnob, S::kLightSwitch, S::kMicrowave}),
            3);
  EXPECT_EQ(KitchenScriptedPolicy::LongestTargetRun(
                {S::kMicrowave, S::kKettle, S::kBurnerKnob, S::kLightSwitch}),
            4);
}

TEST(KitchenPolicyTest, RandomPlansKeepTheirTargetRunsShortWhenAsked) {
  for (int limit : {1, 2, 3}) {
    std::mt19937_64 rng(11);
    std::vector<int> sizes(5, 0);
    int at_limit = 0;
    for (int k = 0; k < 600; ++k) {
      const std::vector<Subtask> plan = KitchenScriptedPolicy::RandomPlan(3, 4, rng, limit);
      ASSERT_GE(plan.size(), 3u);
      ASSERT_LE(plan.size(), 4u);
      ++sizes[plan.size()];
      const int run = KitchenScriptedPolicy::LongestTargetRun(plan);
      ASSERT_LE(run, limit) << "limit " << limit;
      at_limit += run == limit ? 1 : 0;
    }
    EXPECT_GT(sizes[3], 150) << "limit " << limit;
    EXPECT_GT(sizes[4], 150) << "limit " << limit;
    EXPECT_GT(at_limit, 30) << "runs of exactly " << limit << " still occur";
  }
  // Without a limit, some plans hold 3 or more in a row (so the limit above did something).
  std::mt19937_64 rng(11);
  int long_runs = 0;
  for (int k = 0; k < 600; ++k)
    long_runs +=
        KitchenScriptedPolicy::LongestTargetRun(KitchenScriptedPolicy::RandomPlan(3, 4, rng)) >= 3;
  EXPECT_GT(long_runs, 20);
}

}  // namespace
}  // namespace spirl::collect
