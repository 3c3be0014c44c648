// agent.prior_temperature: every load of a run's models (the learner's LoadPretrainedModels,
// an actor's or evaluator's BuildActorModels) sharpens the method's pretrained prior the same
// way, and a prior-initialised policy starts as that sharpened prior: KL 0 to it.

#include "common/model/prior_temperature.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/io/temp_dir.h"
#include "common/model/actor_models.h"
#include "learner/sac/agent_factory.h"
#include "tests/learner/agent_config_errors.h"
#include "tests/learner/service/test_support.h"

namespace spirl::learner {
namespace {

constexpr float kTemperature = 0.25f;

proto::TrainConfig SpirlConfig(const std::string& skill_model,
                               std::optional<float> prior_temperature) {
  proto::TrainConfig c;
  c.set_skill_model(skill_model);
  c.mutable_env()->set_layout("demo");
  c.mutable_agent()->set_method(proto::SPIRL);
  c.mutable_agent()->set_kl_estimate(proto::KL_ANALYTIC);
  if (prior_temperature) c.mutable_agent()->set_prior_temperature(*prior_temperature);
  const Status valid = config::ValidateTrainConfig(&c);
  EXPECT_TRUE(valid.ok()) << valid.ToString();
  return c;
}

nn::DiagGaussian PriorAt(model::SkillPriorNet& prior, nn::Tape& tape, const nn::Matrix& states) {
  return prior.Forward(tape, tape.Constant(states), /*training=*/false).gaussian();
}

TEST(PriorTemperatureTest, TheLearnerAndTheActorsLoadTheSamePriorWithItsStdsScaled) {
  auto dir = io::TempDirectory::Create("spirl_prior_temperature_");
  ASSERT_TRUE(dir.ok());
  const std::string skills = dir->File("skills");
  ASSERT_TRUE(testing::SaveSmallSkillModel(skills).ok());
  const proto::TrainConfig plain_config = SpirlConfig(skills, std::nullopt);
  const proto::TrainConfig tempered_config = SpirlConfig(skills, kTemperature);
  auto plain = LoadPretrainedModels(plain_config);
  auto learner = LoadPretrainedModels(tempered_config);
  ASSERT_TRUE(plain.ok() && learner.ok());
  proto::MazeEnvConfig maze;
  maze.set_layout("demo");
  auto maze_options = envs::MazeEnvOptionsFromConfig(maze);
  ASSERT_TRUE(maze_options.ok());
  const ObsSpec spec = envs::MazeObservationSpec(*maze_options);
  auto actor = model::BuildActorModels(tempered_config, spec, 2);
  ASSERT_TRUE(actor.ok()) << actor.status().ToString();

  nn::Rng rng(5);
  const int prior_dim = plain->skill.model->prior().input_dim();
  const nn::Matrix states = rng.NormalMatrix(prior_dim, 16) * 2.0f;
  nn::Tape tape;
  const nn::DiagGaussian p = PriorAt(plain->skill.model->prior(), tape, states);
  const nn::DiagGaussian on_learner = PriorAt(learner->skill.model->prior(), tape, states);
  const nn::DiagGaussian on_actor = PriorAt(actor->skill.model->prior(), tape, states);
  EXPECT_TRUE(on_learner.mean.value().isApprox(p.mean.value(), 1e-6f));
  // Shifted by log t wherever the pretrained prior's log-std is inside its bounds [-10, 2]
  // (beyond them the clamp hides the raw value).
  int inside = 0;
  for (Eigen::Index i = 0; i < p.log_std.value().size(); ++i) {
    const float before = p.log_std.value()(i);
    if (before <= -10.0f || before >= 2.0f) continue;
    ++inside;
    EXPECT_NEAR(on_learner.log_std.value()(i), before + std::log(kTemperature), 1e-5f) << i;
  }
  EXPECT_GT(inside, p.log_std.value().size() / 2);
  EXPECT_EQ(on_actor.mean.value(), on_learner.mean.value());
  EXPECT_EQ(on_actor.log_std.value(), on_learner.log_std.value());

  // The policy starts as the sharpened prior and is regularised towards it: KL 0 at step 0,
  // where the pretrained prior would see sum_d (-log t + t^2 / 2 - 1/2).
  auto agent = CreateSacAgent(tempered_config, *learner, spec, 2);
  ASSERT_TRUE(agent.ok()) << agent.status().ToString();
  const nn::Matrix obs = rng.NormalMatrix(spec.dim, 16);
  EXPECT_LT((*agent)->Divergence(obs, &rng).cwiseAbs().maxCoeff(), 1e-4f);
  proto::TrainConfig sharpened_start = plain_config;
  sharpened_start.mutable_agent()->set_policy_init_temperature(kTemperature);
  auto sharpened = CreateSacAgent(sharpened_start, *plain, spec, 2);
  ASSERT_TRUE(sharpened.ok()) << sharpened.status().ToString();
  const double kl = 2.0 * (-std::log(kTemperature) + 0.5 * kTemperature * kTemperature - 0.5);
  EXPECT_NEAR((*sharpened)->Divergence(obs, &rng).mean(), kl, 1e-3);
}

TEST(PriorTemperatureTest, SharpensOnlyThePriorTheMethodUses) {
  auto dir = io::TempDirectory::Create("spirl_prior_temperature_");
  ASSERT_TRUE(dir.ok());
  ASSERT_TRUE(testing::SaveSmallSkillModel(dir->File("skills")).ok());
  auto load = [&] {
    auto skill = model::LoadSkillModel(dir->File("skills"));
    EXPECT_TRUE(skill.ok());
    return std::move(skill).value();
  };
  model::LoadedSkillModel skill = load();
  model::LoadedFlatPrior flat;  // any SkillPriorNet stands in for the flat p(a | s)
  nn::Rng init(2);
  const int input_dim = skill.model->prior().input_dim();
  flat.net = std::make_unique<model::SkillPriorNet>("flat", skill.spec.model(), input_dim, &init);
  nn::Rng rng(3);
  const nn::Matrix states = rng.NormalMatrix(input_dim, 8);
  auto log_std = [&](model::SkillPriorNet& prior) {
    nn::Tape tape;
    return nn::Matrix(PriorAt(prior, tape, states).log_std.value());
  };
  const nn::Matrix skill_before = log_std(skill.model->prior()), flat_before = log_std(*flat.net);
  auto apply = [&](proto::SacMethod method) {
    proto::SacAgentConfig agent;
    agent.set_method(method);
    agent.set_prior_temperature(0.5f);
    model::ApplyPriorTemperature(agent, &skill, &flat);
  };
  const nn::Matrix skill_halved = skill_before.array() + std::log(0.5f);
  const nn::Matrix flat_halved = flat_before.array() + std::log(0.5f);
  apply(proto::FLAT_PRIOR);
  EXPECT_TRUE(log_std(*flat.net).isApprox(flat_halved, 1e-5f));
  EXPECT_EQ(log_std(skill.model->prior()), skill_before);
  apply(proto::SPIRL);
  EXPECT_TRUE(log_std(skill.model->prior()).isApprox(skill_halved, 1e-5f));
  EXPECT_TRUE(log_std(*flat.net).isApprox(flat_halved, 1e-5f));
  apply(proto::SSP_NO_PRIOR);  // no pretrained prior: nothing changes
  apply(proto::FLAT_SAC);
  EXPECT_TRUE(log_std(skill.model->prior()).isApprox(skill_halved, 1e-5f));
  EXPECT_TRUE(log_std(*flat.net).isApprox(flat_halved, 1e-5f));
}

TEST(PriorTemperatureTest, IsInZeroOneAndOnlyForMethodsWithAPretrainedPrior) {
  auto resolve = [](proto::SacMethod method, float temperature) {
    return testing::AgentConfigErrors(
        method, [&](proto::SacAgentConfig* c) { c->set_prior_temperature(temperature); });
  };
  for (proto::SacMethod method : {proto::SPIRL, proto::FLAT_PRIOR, proto::BC_SAC})
    EXPECT_EQ(resolve(method, 0.5f), "OK") << proto::SacMethod_Name(method);
  EXPECT_EQ(resolve(proto::SPIRL, 1.0f), "OK");
  for (float bad : {0.0f, -0.5f, 1.5f, std::nanf("")})
    EXPECT_NE(resolve(proto::SPIRL, bad).find("prior_temperature: must be in (0, 1]"),
              std::string::npos)
        << bad;
  for (proto::SacMethod method : {proto::SSP_NO_PRIOR, proto::SSP_ENTROPY, proto::FLAT_SAC}) {
    const std::string error = resolve(method, 0.5f);
    EXPECT_NE(error.find("prior_temperature"), std::string::npos) << error;
    EXPECT_NE(error.find(proto::SacMethod_Name(method) + " has none"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace spirl::learner
