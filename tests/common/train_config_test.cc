// The downstream task's domain in TrainConfig (common/config/train_config.h): maze configs
// resolve exactly as before, block-stacking configs get their own defaults, contradictions
// are refused, and the service's config fingerprint tells the domains and tasks apart.
#include "common/config/train_config.h"

#include <gtest/gtest.h>

#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "common/nn/distributions/gaussian_math.h"
#include "common/nn/random.h"
#include "proto/sac.pb.h"
#include "proto/service.pb.h"

namespace spirl::config {
namespace {

proto::TrainConfig Parse(const std::string& text) {
  auto c = ParseTextConfig<proto::TrainConfig>(text, "test");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? *c : proto::TrainConfig();
}

// The method lists that error messages name come from the predicates themselves.
TEST(MethodNamesTest, NamesTheMethodsEachPredicateHoldsForInTheEnumsOrder) {
  EXPECT_EQ(MethodNames(IsKlSkillMethod), "SPIRL, SSP_NO_PRIOR");
  EXPECT_EQ(MethodNames(IsKlMethod), "SPIRL, SSP_NO_PRIOR, FLAT_PRIOR");
  EXPECT_EQ(MethodNames(IsEntropyMethod), "FLAT_SAC, BC_SAC, SSP_ENTROPY");
  EXPECT_EQ(MethodNames(IsSkillMethod), "SPIRL, SSP_NO_PRIOR, SSP_ENTROPY");
}

TEST(TrainDomainTest, AMazeConfigResolvesAsBeforeBlockStackingExisted) {
  proto::TrainConfig c = Parse(R"(skill_model: "s" env { layout: "target40" })");
  ASSERT_TRUE(ValidateTrainConfig(&c).ok());
  EXPECT_EQ(TrainDomain(c).value(), "maze");
  EXPECT_FALSE(c.has_block_stack());
  EXPECT_TRUE(c.domain().empty());
  ASSERT_EQ(c.agent().policy_extra_obs_parts_size(), 1);
  EXPECT_EQ(c.agent().policy_extra_obs_parts(0), "position");
  proto::TrainConfig empty = Parse(R"(skill_model: "s")");
  ASSERT_TRUE(ValidateTrainConfig(&empty).ok());
  EXPECT_EQ(empty.env().layout(), "demo");
}

TEST(TrainDomainTest, NStepTargetsStayUnsetByDefaultAndAreBounded) {
  // Unset (0) means one step and is not written back, so configs of earlier runs resume.
  proto::TrainConfig c = Parse(R"(skill_model: "s")");
  ASSERT_TRUE(ValidateTrainConfig(&c).ok());
  EXPECT_EQ(c.n_step_targets(), 0u);
  proto::TrainConfig five = Parse(R"(skill_model: "s" n_step_targets: 5)");
  EXPECT_TRUE(ValidateTrainConfig(&five).ok());
  proto::TrainConfig too_many = Parse(R"(skill_model: "s" n_step_targets: 1000)");
  const Status s = ValidateTrainConfig(&too_many);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.ToString().find("n_step_targets"), std::string::npos) << s.ToString();
}

TEST(TrainDomainTest, BootstrappingAtTheTimeLimitNeedsOneStepTargets) {
  proto::TrainConfig one = Parse(R"(skill_model: "s" bootstrap_at_time_limit: true)");
  EXPECT_TRUE(ValidateTrainConfig(&one).ok());
  proto::TrainConfig five =
      Parse(R"(skill_model: "s" bootstrap_at_time_limit: true n_step_targets: 5)");
  const Status s = ValidateTrainConfig(&five);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.ToString().find("bootstrap_at_time_limit"), std::string::npos) << s.ToString();
  EXPECT_NE(s.ToString().find("n_step_targets 5"), std::string::npos) << s.ToString();
}

TEST(TrainDomainTest, ABlockStackConfigGetsTheBlocksAsPolicyExtrasAndNoMazeDefaults) {
  proto::TrainConfig c = Parse(R"(skill_model: "s" block_stack { num_blocks: 11 })");
  Status s = ValidateTrainConfig(&c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(TrainDomain(c).value(), "block_stack");
  EXPECT_FALSE(c.has_env()) << "the maze default layout must not be filled in";
  ASSERT_EQ(c.agent().policy_extra_obs_parts_size(), 1);
  EXPECT_EQ(c.agent().policy_extra_obs_parts(0), "blocks");
  // Validation is idempotent (a resumed run compares the stored config).
  proto::TrainConfig again = c;
  ASSERT_TRUE(ValidateTrainConfig(&again).ok());
  EXPECT_EQ(PrintTextConfig(again), PrintTextConfig(c));
}

TEST(TrainDomainTest, TheDomainNameAloneSelectsBlockStacking) {
  proto::TrainConfig c = Parse(R"(skill_model: "s" domain: "block_stack")");
  ASSERT_TRUE(ValidateTrainConfig(&c).ok());
  EXPECT_TRUE(c.has_block_stack());
  EXPECT_FALSE(c.has_env());
}

TEST(TrainDomainTest, FlatSacOnBlocksSeesEverythingWithoutExtras) {
  proto::TrainConfig c = Parse(R"(domain: "block_stack" agent { method: FLAT_SAC })");
  ASSERT_TRUE(ValidateTrainConfig(&c).ok());
  EXPECT_EQ(c.agent().policy_extra_obs_parts_size(), 0);
}

TEST(TrainDomainTest, RefusesAnUnknownDomainNamingTheField) {
  proto::TrainConfig c = Parse(R"(skill_model: "s" domain: "toaster")");
  Status s = ValidateTrainConfig(&c);
  ASSERT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("domain"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("toaster"), std::string::npos) << s.ToString();
}

TEST(TrainDomainTest, RefusesTheMazeTaskInABlockStackConfig) {
  proto::TrainConfig c = Parse(R"(skill_model: "s" domain: "block_stack" env { layout: "demo" })");
  Status s = ValidateTrainConfig(&c);
  ASSERT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("env"), std::string::npos) << s.ToString();
}

proto::ServiceConfig Service(const std::string& train) {
  proto::ServiceConfig s;
  *s.mutable_train() = Parse(train);
  EXPECT_TRUE(ValidateTrainConfig(s.mutable_train()).ok());
  return s;
}

TEST(TrainDomainTest, TheFingerprintTellsTheDomainsAndTheBlockTasksApart) {
  const std::string maze = ConfigFingerprint(Service(R"(skill_model: "s" env { layout: "demo" })"));
  const std::string blocks11 =
      ConfigFingerprint(Service(R"(skill_model: "s" block_stack { num_blocks: 11 })"));
  const std::string blocks5 =
      ConfigFingerprint(Service(R"(skill_model: "s" block_stack { num_blocks: 5 })"));
  EXPECT_NE(maze, blocks11);
  EXPECT_NE(blocks11, blocks5);
  // Paths still do not enter.
  EXPECT_EQ(blocks11, ConfigFingerprint(
                          Service(R"(skill_model: "elsewhere" block_stack { num_blocks: 11 })")));
  // Kitchen tasks enter too: another subtask order is another task.
  const std::string kitchen = ConfigFingerprint(Service(R"(skill_model: "s" kitchen { })"));
  const std::string kettle_first = ConfigFingerprint(
      Service(R"(skill_model: "s" kitchen { tasks: "kettle" tasks: "microwave" })"));
  EXPECT_NE(kitchen, maze);
  EXPECT_NE(kitchen, kettle_first);
}

}  // namespace
}  // namespace spirl::config

namespace spirl::config {
namespace {

TEST(SacAgentConfigTest, PriorCacheEntriesArePowersOfTwoOrZeroAndStayUnsetWhenUnset) {
  for (const char* ok : {"0", "1", "4096", "16777216"}) {
    proto::TrainConfig c =
        Parse(std::string(R"(skill_model: "s" agent { prior_cache_entries: )") + ok + " }");
    EXPECT_TRUE(ValidateTrainConfig(&c).ok()) << ok;
  }
  for (const char* bad : {"3", "1000", "33554432"}) {
    proto::TrainConfig c =
        Parse(std::string(R"(skill_model: "s" agent { prior_cache_entries: )") + bad + " }");
    const Status s = ValidateTrainConfig(&c);
    EXPECT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.message().find("prior_cache_entries"), std::string::npos) << s.message();
  }
  // Unset stays unset (the agent uses its default), so older configs keep their fingerprint.
  proto::TrainConfig c = Parse(R"(skill_model: "s")");
  ASSERT_TRUE(ValidateTrainConfig(&c).ok());
  EXPECT_FALSE(c.agent().has_prior_cache_entries());
}

// A sharpened start's KL is the closed-form KL of a Gaussian whose std is T times its prior's
// at the same mean, over every latent dimension; unset, the policy is its prior (0).
TEST(SacAgentConfigTest, PolicyInitKlIsTheClosedFormKlOfTheSharpenedGaussian) {
  proto::SacAgentConfig agent;
  EXPECT_EQ(PolicyInitKl(agent, 10), 0.0);
  nn::Rng rng(3);
  for (const float t : {1.0f, 0.5f, 0.25f, 0.1f}) {
    agent.set_policy_init_temperature(t);
    for (const int dims : {1, 10}) {
      const nn::Matrix mean = rng.NormalMatrix(dims, 4);
      const nn::Matrix log_std = rng.NormalMatrix(dims, 4);
      const nn::RowVector kl =
          nn::GaussianKl(mean, nn::Matrix(log_std.array() + std::log(t)), mean, log_std);
      EXPECT_NEAR(PolicyInitKl(agent, dims), kl.minCoeff(), 1e-4) << t << " " << dims;
      EXPECT_NEAR(PolicyInitKl(agent, dims), kl.maxCoeff(), 1e-4) << t << " " << dims;
    }
  }
  agent.set_policy_init_temperature(0.5f);
  EXPECT_NEAR(PolicyInitKl(agent, 10), 3.18147, 1e-4);  // 10 (1/8 + log 2 - 1/2)
}

// --method over a config's method: crossing between the KL and the entropy methods clears
// the settings of the old family (they would be misread or refused), staying within one
// keeps them, and the cleared ones are reported.
TEST(SwitchMethodTest, CrossingBetweenKlAndEntropyMethodsClearsTheOldFamilysSettings) {
  const char* kKitchenLike = R"(skill_model: "s"
      agent { method: SPIRL target_divergence: 5 kl_estimate: KL_ANALYTIC clip_q_target: true })";
  proto::TrainConfig to_ssp = Parse(kKitchenLike);
  EXPECT_TRUE(SwitchMethod(&to_ssp, proto::SSP_NO_PRIOR).empty());
  EXPECT_EQ(to_ssp.agent().method(), proto::SSP_NO_PRIOR);
  EXPECT_FLOAT_EQ(to_ssp.agent().target_divergence(), 5.0f);
  EXPECT_EQ(to_ssp.agent().kl_estimate(), proto::KL_ANALYTIC);

  proto::TrainConfig to_entropy = Parse(kKitchenLike);
  std::vector<std::string> notes = SwitchMethod(&to_entropy, proto::SSP_ENTROPY);
  ASSERT_EQ(notes.size(), 3u);
  EXPECT_NE(notes[0].find("agent.target_divergence 5"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("KL_ANALYTIC"), std::string::npos) << notes[1];
  EXPECT_NE(notes[2].find("agent.clip_q_target"), std::string::npos) << notes[2];
  EXPECT_EQ(to_entropy.agent().method(), proto::SSP_ENTROPY);
  EXPECT_FALSE(to_entropy.agent().has_target_divergence());
  EXPECT_EQ(to_entropy.agent().kl_estimate(), proto::KL_ESTIMATE_DEFAULT);
  // An entropy method's targets are never clipped (SacAgent refuses the field for them).
  EXPECT_FALSE(to_entropy.agent().clip_q_target());
  // Before the switch this config was refused (kl_estimate and clip_q_target with an entropy
  // method); now it validates, with the entropy method's own target.
  EXPECT_TRUE(ValidateTrainConfig(&to_entropy).ok());

  // From an entropy config (no method set = SPIRL is not one) to a KL method.
  proto::TrainConfig sac =
      Parse(R"(skill_model: "s" agent { method: FLAT_SAC target_divergence: 4 })");
  notes = SwitchMethod(&sac, proto::FLAT_PRIOR);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_FALSE(sac.agent().has_target_divergence());
  proto::TrainConfig unset = Parse(R"(skill_model: "s" agent { target_divergence: 1 })");
  EXPECT_TRUE(SwitchMethod(&unset, proto::SSP_NO_PRIOR).empty());  // default SPIRL: KL to KL
  EXPECT_FLOAT_EQ(unset.agent().target_divergence(), 1.0f);
}

}  // namespace
}  // namespace spirl::config
