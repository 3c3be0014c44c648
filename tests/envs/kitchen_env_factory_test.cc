// The environment factory's kitchen domain (actor/envs/env_factory.h): the task from a
// TrainConfig's `kitchen` or its domain name, refusals of contradictory configs, the
// episode score, and the train-config domain rules (common/config/train_config.h).
#include <gtest/gtest.h>

#include <vector>

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "envs/env_factory.h"
#include "envs/kitchen/kitchen_env.h"
#include "proto/kitchen.pb.h"
#include "proto/skill_model.pb.h"

namespace spirl::envs {
namespace {

TEST(KitchenEnvFactoryTest, MakesTheKitchenTaskWhenKitchenIsSet) {
  proto::TrainConfig c;
  c.mutable_kitchen()->set_episode_length(50);
  c.mutable_kitchen()->add_tasks("kettle");
  auto env = MakeEnv(c);
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  auto* kitchen = dynamic_cast<KitchenEnv*>(env->get());
  ASSERT_NE(kitchen, nullptr);
  EXPECT_EQ(kitchen->options().episode_length, 50);
  ASSERT_EQ(kitchen->options().tasks.size(), 1u);
  EXPECT_EQ((*env)->observation_spec().dim, 31);
  EXPECT_EQ((*env)->action_spec().dim, 4);
}

TEST(KitchenEnvFactoryTest, TheDomainNameAloneGivesTheOrderedFourSubtaskTargetTask) {
  proto::TrainConfig c;
  c.set_domain("kitchen");
  auto env = MakeEnv(c);
  ASSERT_TRUE(env.ok()) << env.status().ToString();
  const KitchenEnvOptions& o = dynamic_cast<KitchenEnv*>(env->get())->options();
  EXPECT_EQ(o.tasks.size(), 4u);
  EXPECT_TRUE(o.ordered_rewards);
  EXPECT_EQ(o.episode_length, 280);
}

TEST(KitchenEnvFactoryTest, RefusesAnotherDomainsTaskOrAKitchenTaskElsewhere) {
  proto::TrainConfig both;
  both.set_domain("kitchen");
  both.mutable_env()->set_layout("demo");
  auto env = MakeEnv(both);
  ASSERT_FALSE(env.ok());
  EXPECT_NE(env.status().message().find("env"), std::string::npos);
  proto::TrainConfig maze;
  maze.set_domain("maze");
  maze.mutable_kitchen();
  auto refused = MakeEnv(maze);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("kitchen"), std::string::npos);
}

TEST(KitchenEnvFactoryTest, RefusesABadKitchenFieldNamingTheSection) {
  proto::TrainConfig c;
  c.mutable_kitchen()->add_tasks("toaster");
  auto env = MakeEnv(c);
  ASSERT_FALSE(env.ok());
  EXPECT_NE(env.status().ToString().find("kitchen"), std::string::npos);
  EXPECT_NE(env.status().ToString().find("toaster"), std::string::npos);
}

TEST(KitchenEnvFactoryTest, BatchesShareTheModelAndTheScoreIsSubtasksCompleted) {
  proto::TrainConfig c;
  c.set_domain("kitchen");
  auto batch = MakeEnvBatch(c, 3);
  ASSERT_TRUE(batch.ok()) << batch.status().ToString();
  auto name = EpisodeScoreName(c);
  ASSERT_TRUE(name.ok());
  EXPECT_EQ(*name, "subtasks_completed");
  auto env = MakeEnv(c);
  ASSERT_TRUE(env.ok());
  auto* kitchen = dynamic_cast<KitchenEnv*>(env->get());
  std::vector<float> obs(kitchen->observation_spec().dim);
  kitchen->Reset(0, obs);
  EXPECT_EQ(kitchen->episode_score(), 0.0);
  kitchen->SetDoorAngle(1.0);
  const float hold[4] = {0, 0, 0, -1};
  kitchen->Step(hold, obs);
  EXPECT_EQ(kitchen->episode_score(), 1.0);
}

TEST(KitchenEnvFactoryTest, TrainConfigValidationKeepsTheKitchenTaskAndNeedsNoExtraPolicyInputs) {
  proto::TrainConfig c;
  c.set_domain("kitchen");
  c.set_skill_model("runs/kitchen/pretrain");
  ASSERT_TRUE(config::ValidateTrainConfig(&c).ok());
  EXPECT_TRUE(c.has_kitchen());
  EXPECT_TRUE(c.agent().policy_extra_obs_parts().empty());
  EXPECT_TRUE(c.agent().no_policy_extra_obs());
  proto::TrainConfig implied;
  implied.mutable_kitchen();
  auto domain = config::TrainDomain(implied);
  ASSERT_TRUE(domain.ok());
  EXPECT_EQ(*domain, "kitchen");
}

TEST(KitchenEnvFactoryTest, TheDeployConfigsParseAndTrainConfigsMakeTheTargetTask) {
  const std::string dir = SPIRL_SOURCE_DIR "/deploy/configs/kitchen/";
  for (const char* name : {"train_kitchen_spirl.pbtxt", "train_kitchen_sac.pbtxt",
                           "train_kitchen_flat_prior.pbtxt", "train_kitchen_bc_sac.pbtxt"}) {
    SCOPED_TRACE(name);
    auto c = config::LoadTextConfig<proto::TrainConfig>(dir + name);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ASSERT_TRUE(config::ValidateTrainConfig(&*c).ok());
    EXPECT_EQ(c->agent().critic_hidden_size(), 5);
    EXPECT_EQ(c->run().run_dir().rfind("runs/kitchen/", 0), 0u) << c->run().run_dir();
    auto env = MakeEnv(*c);
    ASSERT_TRUE(env.ok()) << env.status().ToString();
    EXPECT_TRUE(dynamic_cast<KitchenEnv*>(env->get())->options().ordered_rewards);
  }
  for (const char* name : {"pretrain_kitchen.pbtxt", "pretrain_kitchen_flat.pbtxt"}) {
    auto c = config::LoadTextConfig<proto::PretrainConfig>(dir + name);
    ASSERT_TRUE(c.ok()) << name << ": " << c.status().ToString();
    EXPECT_EQ(c->dataset(), "data/kitchen.spirlds");
  }
  auto spirl = config::LoadTextConfig<proto::PretrainConfig>(dir + "pretrain_kitchen.pbtxt");
  ASSERT_TRUE(spirl.ok());
  EXPECT_FLOAT_EQ(spirl->beta(), 5e-4f);
  EXPECT_EQ(spirl->model().decoder(), proto::SkillModelConfig::CLOSED_LOOP);
  auto collect = config::LoadTextConfig<proto::KitchenCollectConfig>(dir + "kitchen_collect.pbtxt");
  ASSERT_TRUE(collect.ok()) << collect.status().ToString();
  EXPECT_EQ(collect->out(), "data/kitchen.spirlds");
}

}  // namespace
}  // namespace spirl::envs
