// The SAC agent's update rule on tiny networks: prior initialisation, the KL term, done
// masking in the critic target, the temperature's direction, and every method runs.

#include "learner/sac/sac_agent.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <iomanip>
#include <optional>
#include <set>
#include <span>
#include <string>

#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/model/skill_model_config.h"
#include "common/nn/gradient_check.h"
#include "learner/pretrain/flat_prior_trainer.h"
#include "learner/sac/q_health_monitor.h"
#include "tests/learner/agent_config_errors.h"

namespace spirl::learner {
namespace {

struct Fixture {
  ObsSpec spec;
  std::unique_ptr<model::SkillModel> skill;
  explicit Fixture(const std::function<void(proto::SkillModelConfig*)>& edit_model = nullptr) {
    spec.Add("position", 2);
    spec.Add("velocity", 2);
    spec.Add("walls", 4);
    proto::SkillModelConfig c;
    c.set_horizon(3);
    c.set_latent_dim(2);
    c.set_hidden(8);
    c.set_prior_layers(3);
    if (edit_model) edit_model(&c);
    config::ConfigErrors errors;
    model::ResolveSkillModelConfig(&c, "maze", errors);
    nn::Rng rng(1);
    skill = std::make_unique<model::SkillModel>(
        c, model::SkillModelDims{.action_dim = 2, .prior_input_dim = 6}, &rng);
    // Give the prior non-trivial BatchNorm statistics, as pretraining would.
    nn::Tape tape;
    for (int i = 0; i < 20; ++i)
      skill->prior().Forward(tape, tape.Constant(rng.NormalMatrix(6, 32) * 2.0f), true);
  }
  std::unique_ptr<SacAgent> Agent(
      proto::SacMethod method, float alpha = 1.0f, uint64_t seed = 3,
      std::optional<float> target = std::nullopt,
      const std::function<void(proto::SacAgentConfig*)>& edit = nullptr) {
    proto::SacAgentConfig c;
    c.set_method(method);
    c.add_critic_hidden(16);
    c.add_critic_hidden(16);
    c.add_flat_policy_hidden(16);
    c.set_batch_size(8);
    c.set_initial_alpha(alpha);
    if (target) c.set_target_divergence(*target);
    if (edit) edit(&c);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    EXPECT_TRUE(errors.ok());
    auto agent = SacAgent::Create(c, spec, 2, skill.get(), seed);
    EXPECT_TRUE(agent.ok()) << agent.status().ToString();
    return std::move(agent).value();
  }
  replay::TransitionBatch Batch(int n, uint64_t seed, float done) const {
    nn::Rng rng(seed);
    return {rng.NormalMatrix(spec.dim, n), rng.UniformMatrix(2, n, -2, 2),
            rng.UniformMatrix(1, n, 0, 1), rng.NormalMatrix(spec.dim, n),
            nn::Matrix::Constant(1, n, done)};
  }
};

TEST(SacAgentTest, SpirlPolicyStartsEqualToThePrior) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  nn::Rng rng(4);
  const nn::Matrix obs = rng.NormalMatrix(f.spec.dim, 5);
  // The policy sees the prior's inputs plus the position (zero-initialised weights).
  // Policy input = the prior's inputs (maze default: walls, then velocity) + position.
  const nn::Matrix policy_in = agent->PolicyInput(obs);
  ASSERT_EQ(policy_in.rows(), 6 + 2);
  EXPECT_TRUE(policy_in.topRows(4).isApprox(obs.bottomRows(4)));           // walls
  EXPECT_TRUE(policy_in.middleRows(4, 2).isApprox(obs.middleRows(2, 2)));  // velocity
  EXPECT_TRUE(policy_in.bottomRows(2).isApprox(obs.topRows(2)));           // position
  // The sampled KL(pi || prior) is exactly zero only if log pi = log p at every sample.
  EXPECT_LT(agent->Divergence(obs, &rng).cwiseAbs().maxCoeff(), 1e-5f);
}

// The executed skill of a prior-initialised SPIRL policy: with SKILL_SQUASH_SCALED_TANH its
// mean action is skill_scale * tanh(mode / skill_scale), the prior's mode itself as the scale
// grows (the latent the decoder was trained on); with the reference's squash it is
// skill_scale * tanh(mode).
TEST(SacAgentTest, TheScaledSquashExecutesThePriorsOwnSkillsAsItsScaleGrows) {
  Fixture f;
  auto scaled = [&](float scale) {
    return f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [scale](proto::SacAgentConfig* c) {
      c->set_skill_squash(proto::SKILL_SQUASH_SCALED_TANH);
      c->set_skill_scale(scale);
    });
  };
  auto wide = scaled(1000.0f), three = scaled(3.0f);
  auto reference = f.Agent(proto::SPIRL);
  nn::Rng rng(4);
  const nn::Matrix obs = rng.NormalMatrix(f.spec.dim, 1) * 3.0f;  // a mode beyond tanh's bulk
  const std::span<const float> o(obs.data(), obs.size());
  nn::Tape tape;
  const nn::Vector mode =
      f.skill->prior()
          .Forward(tape, tape.Constant(wide->PolicyInput(obs).topRows(6)), false)
          .Mode()
          .col(0);
  const nn::Vector z_wide = wide->Act(o, &rng, /*deterministic=*/true);
  EXPECT_TRUE(z_wide.isApprox(mode, 1e-4f)) << z_wide << "\nvs\n" << mode;
  const nn::Vector z_three = three->Act(o, &rng, /*deterministic=*/true);
  const nn::Vector expected_three = 3.0f * (mode / 3.0f).array().tanh();
  EXPECT_TRUE(z_three.isApprox(expected_three, 1e-5f)) << z_three << "\nvs\n" << expected_three;
  const nn::Vector z_reference = reference->Act(o, &rng, /*deterministic=*/true);
  const nn::Vector expected_reference = 2.0f * mode.array().tanh();
  EXPECT_TRUE(z_reference.isApprox(expected_reference, 1e-5f)) << z_reference << "\nvs\n"
                                                               << expected_reference;
  EXPECT_GT((z_wide - z_reference).cwiseAbs().maxCoeff(), 1e-2f);
  // The update uses the same executed skill: a batch trains with finite losses.
  const SacMetrics m = three->Update(f.Batch(8, 9, 0.0f), &rng);
  EXPECT_TRUE(std::isfinite(m.critic_loss) && std::isfinite(m.policy_loss));
}

// SKILL_SQUASH_SCALED_TANH needs a KL skill method: named in the error for the others, and cleared
// (with a note) when --method switches to one of them.
TEST(SacAgentTest, TheScaledSquashIsForTheKlSkillMethodsOnly) {
  auto resolve = [](proto::SacMethod m) {
    proto::SacAgentConfig c;
    c.set_method(m);
    c.set_skill_squash(proto::SKILL_SQUASH_SCALED_TANH);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    return errors.ToStatus();
  };
  for (proto::SacMethod m : {proto::SSP_ENTROPY, proto::FLAT_SAC, proto::FLAT_PRIOR}) {
    const Status s = resolve(m);
    ASSERT_FALSE(s.ok()) << proto::SacMethod_Name(m);
    EXPECT_NE(s.ToString().find("skill_squash"), std::string::npos) << s.ToString();
  }
  for (proto::SacMethod m : {proto::SPIRL, proto::SSP_NO_PRIOR})
    EXPECT_TRUE(resolve(m).ok()) << proto::SacMethod_Name(m);
  proto::TrainConfig t;
  t.mutable_agent()->set_skill_squash(proto::SKILL_SQUASH_SCALED_TANH);
  EXPECT_TRUE(config::SwitchMethod(&t, proto::SSP_NO_PRIOR).empty());
  EXPECT_EQ(t.agent().skill_squash(), proto::SKILL_SQUASH_SCALED_TANH);
  const std::vector<std::string> cleared = config::SwitchMethod(&t, proto::SSP_ENTROPY);
  ASSERT_EQ(cleared.size(), 1u);
  EXPECT_NE(cleared[0].find("skill_squash"), std::string::npos) << cleared[0];
  EXPECT_EQ(t.agent().skill_squash(), proto::SKILL_SQUASH_DEFAULT);
}

// SKILL_SQUASH_BOX: each latent dimension squashed into its own interval, slope 1 at its
// centre (a prior-initialised policy executes nearly the prior's skills there), never outside
// it, and differentiable as the finite differences say.
TEST(SacAgentTest, TheBoxSquashKeepsEachDimensionInItsIntervalWithSlopeOneAtItsCentre) {
  Fixture f;
  const std::vector<float> low = {-0.5f, 1.0f}, high = {2.5f, 1.2f};
  auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
    c->set_skill_squash(proto::SKILL_SQUASH_BOX);
    for (float x : low) c->add_skill_low(x);
    for (float x : high) c->add_skill_high(x);
  });
  model::PolicyNet& policy = agent->policy();
  const nn::Vector centre = nn::Vector{{1.0f, 1.1f}};
  const nn::Vector at_centre = policy.Execute(nn::Matrix(centre)).col(0);
  EXPECT_TRUE(at_centre.isApprox(centre, 1e-6f)) << at_centre;
  const float eps = 1e-3f;
  for (int d = 0; d < 2; ++d) {
    nn::Matrix plus = centre, minus = centre;
    plus(d, 0) += eps;
    minus(d, 0) -= eps;
    const float slope = (policy.Execute(plus)(d, 0) - policy.Execute(minus)(d, 0)) / (2 * eps);
    EXPECT_NEAR(slope, 1.0f, 1e-2f) << "dimension " << d;
  }
  nn::Rng rng(3);
  const nn::Matrix u = rng.NormalMatrix(2, 500) * 20.0f;
  const nn::Matrix z = policy.Execute(u);
  for (int d = 0; d < 2; ++d) {
    EXPECT_GE(z.row(d).minCoeff(), low[d]) << "dimension " << d;
    EXPECT_LE(z.row(d).maxCoeff(), high[d]) << "dimension " << d;
    EXPECT_GT(z.row(d).maxCoeff() - z.row(d).minCoeff(), 0.9f * (high[d] - low[d]));
  }
  // The Var path gives the Matrix path's values and finite-difference gradients.
  const nn::Matrix probe = rng.NormalMatrix(2, 4) * 1.5f;
  nn::Tape tape;
  EXPECT_TRUE(policy.Execute(tape.Constant(probe)).value().isApprox(policy.Execute(probe), 1e-5f));
  const nn::GradientCheckResult check = nn::CheckGradients(
      [&](nn::Tape&, const std::vector<nn::Var>& in) { return policy.Execute(in[0]); }, {probe},
      {.step = 1e-3f});
  EXPECT_TRUE(check.ok) << check.worst;
  // The update trains through it with finite losses.
  const SacMetrics m = agent->Update(f.Batch(8, 9, 0.0f), &rng);
  EXPECT_TRUE(std::isfinite(m.critic_loss) && std::isfinite(m.policy_loss));
}

// SKILL_SQUASH_BOX needs its box, one interval per latent dimension, each non-empty, and a KL
// skill method; each mistake is named.
TEST(SacAgentTest, TheBoxSquashRefusesAMissingWrongSizedOrEmptyBox) {
  auto resolve = [](proto::SacMethod m, std::vector<float> low, std::vector<float> high) {
    proto::SacAgentConfig c;
    c.set_method(m);
    c.set_skill_squash(proto::SKILL_SQUASH_BOX);
    for (float x : low) c.add_skill_low(x);
    for (float x : high) c.add_skill_high(x);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    return errors.ToStatus().ToString();
  };
  EXPECT_NE(resolve(proto::SPIRL, {}, {}).find("skill_low"), std::string::npos);
  EXPECT_NE(resolve(proto::SPIRL, {0, 0}, {1}).find("skill_low"), std::string::npos);
  EXPECT_NE(resolve(proto::SPIRL, {0, 1}, {1, 1}).find("dimension 1"), std::string::npos);
  EXPECT_NE(resolve(proto::SPIRL, {0, NAN}, {1, 1}).find("dimension 1"), std::string::npos);
  EXPECT_NE(resolve(proto::SSP_ENTROPY, {0, 0}, {1, 1}).find("SKILL_SQUASH_BOX is for the KL"),
            std::string::npos);
  EXPECT_EQ(resolve(proto::SPIRL, {0, 0}, {1, 1}), "OK");
  {  // a box without the squash is a mistake too
    proto::SacAgentConfig c;
    c.add_skill_low(0);
    c.add_skill_high(1);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    EXPECT_NE(errors.ToStatus().ToString().find("skill_low"), std::string::npos);
  }
  // The right count is checked against the skills' latent size when the agent is built.
  Fixture f;
  proto::SacAgentConfig c;
  c.set_method(proto::SPIRL);
  c.set_skill_squash(proto::SKILL_SQUASH_BOX);
  for (int d = 0; d < 3; ++d) {
    c.add_skill_low(-1);
    c.add_skill_high(1);
  }
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  ASSERT_TRUE(errors.ToStatus().ok()) << errors.ToStatus().ToString();
  auto agent = SacAgent::Create(c, f.spec, 2, f.skill.get(), 1);
  ASSERT_FALSE(agent.ok());
  EXPECT_NE(agent.status().ToString().find("latent dimensions"), std::string::npos)
      << agent.status().ToString();
  // --method onto an entropy method clears the squash and its box, with a note.
  proto::TrainConfig t;
  *t.mutable_agent() = c;
  const std::vector<std::string> cleared = config::SwitchMethod(&t, proto::SSP_ENTROPY);
  ASSERT_FALSE(cleared.empty());
  EXPECT_NE(cleared[0].find("SKILL_SQUASH_BOX"), std::string::npos) << cleared[0];
  EXPECT_EQ(t.agent().skill_low_size(), 0);
}

TEST(SacAgentTest, WithoutThePriorTheDivergenceIsPositive) {
  Fixture f;
  auto agent = f.Agent(proto::SSP_NO_PRIOR);
  nn::Rng rng(5);
  const nn::Matrix d = agent->Divergence(nn::Rng(6).NormalMatrix(f.spec.dim, 50), &rng);
  EXPECT_GT(d.mean(), 0.0f);  // a fresh policy is not exactly N(0, I)
}

TEST(SacAgentTest, SspEntropyDivergenceIsTheLogDensityOfTheSquashedSkill) {
  Fixture f;
  // Same seed and noise: the same policy and the same u; only z = s tanh(u) is scaled, so
  // log pi(z) moves by exactly -dim(z) log(s2 / s1).
  auto wide = f.Agent(proto::SSP_ENTROPY, 1.0f, 3, std::nullopt,
                      [](proto::SacAgentConfig* c) { c->set_skill_scale(2.0f); });
  auto narrow = f.Agent(proto::SSP_ENTROPY, 1.0f, 3, std::nullopt,
                        [](proto::SacAgentConfig* c) { c->set_skill_scale(0.5f); });
  const nn::Matrix obs = nn::Rng(6).NormalMatrix(f.spec.dim, 40);
  nn::Rng r1(7), r2(7);
  const nn::Matrix d_wide = wide->Divergence(obs, &r1), d_narrow = narrow->Divergence(obs, &r2);
  const nn::Matrix expected = d_narrow.array() - 2.0f * std::log(2.0f / 0.5f);
  EXPECT_TRUE(d_wide.isApprox(expected, 1e-5f)) << d_wide << "\nvs\n" << expected;
  // A log-density, not a KL: no clamp at zero, and it varies from state to state.
  EXPECT_GT(d_wide.maxCoeff() - d_wide.minCoeff(), 0.1f);
}

TEST(SacAgentTest, SspEntropyTargetsTheReferencesEntropyAndStartsFromAFreshPolicy) {
  Fixture f;
  // The reference's target entropy -dim(z) with its one log(s) term: D* = dim - (dim - 1) log s
  // (latent_dim 2, skill_scale 2).
  EXPECT_FLOAT_EQ(f.Agent(proto::SSP_ENTROPY)->target_divergence(), 2.0f - std::log(2.0f));
  EXPECT_FLOAT_EQ(f.Agent(proto::SSP_ENTROPY, 1.0f, 3, 0.5f)->target_divergence(), 0.5f);
  EXPECT_FLOAT_EQ(f.Agent(proto::FLAT_SAC)->target_divergence(), 2.0f);
  // Not initialised from the prior (as SSP_NO_PRIOR): its policy's KL to the prior is not 0.
  auto spirl = f.Agent(proto::SPIRL);
  auto ssp = f.Agent(proto::SSP_ENTROPY);
  nn::ParameterList a = spirl->PolicyParameters(), b = ssp->PolicyParameters();
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (size_t i = 0; i < a.size(); ++i) differs = differs || a[i]->value != b[i]->value;
  EXPECT_TRUE(differs);
}

TEST(SacAgentTest, DoneTransitionsDoNotBootstrap) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  replay::TransitionBatch b = f.Batch(6, 7, /*done=*/1.0f);
  nn::Rng rng(8);
  EXPECT_TRUE(agent->CriticTarget(b, &rng).isApprox(b.reward));
}

TEST(SacAgentTest, TheRewardScaleScalesTheTargetsRewardAndTheQBounds) {
  Fixture f;
  auto plain = f.Agent(proto::SPIRL);
  auto scaled = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt,
                        [](proto::SacAgentConfig* c) { c->set_reward_scale(0.25f); });
  EXPECT_DOUBLE_EQ(plain->reward_scale(), 1.0);     // the default
  replay::TransitionBatch b = f.Batch(6, 8, 1.0f);  // done: the target is the reward alone
  nn::Rng rng(1), rng2(1);
  EXPECT_TRUE(plain->CriticTarget(b, &rng).isApprox(b.reward));
  EXPECT_TRUE(scaled->CriticTarget(b, &rng2).isApprox(0.25f * b.reward));
  QBounds bounds;
  bounds.low = -8;
  bounds.high = 40;
  scaled->SetQBounds(bounds);
  EXPECT_FLOAT_EQ(scaled->q_bounds().low, -2);
  EXPECT_FLOAT_EQ(scaled->q_bounds().high, 10);
  proto::SacAgentConfig c;
  c.set_reward_scale(-1);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  ASSERT_FALSE(errors.ok());
  EXPECT_NE(errors.ToStatus().ToString().find("reward_scale"), std::string::npos);
}

TEST(SacAgentTest, CriticTargetSubtractsAlphaTimesTheNextStateDivergence) {
  Fixture f;
  // Same seed: identical networks; only alpha differs. y(a1) - y(a2) = -gamma (a1 - a2) D(s').
  auto a1 = f.Agent(proto::SSP_NO_PRIOR, 0.5f);
  auto a2 = f.Agent(proto::SSP_NO_PRIOR, 2.0f);
  replay::TransitionBatch b = f.Batch(6, 9, /*done=*/0.0f);
  nn::Rng r1(10), r2(10), r3(10);
  const nn::Matrix y1 = a1->CriticTarget(b, &r1), y2 = a2->CriticTarget(b, &r2);
  // The divergence comes from the same noise: CriticTarget samples z' first, then the KL.
  const nn::Matrix d = a1->Divergence(b.next_obs, &r3);
  const nn::Matrix expected = -0.99f * (0.5f - 2.0f) * d;
  EXPECT_TRUE((y1 - y2).isApprox(expected, 1e-3f)) << (y1 - y2) << "\nvs\n" << expected;
  EXPECT_GT(d.cwiseAbs().maxCoeff(), 0.0f);  // the KL term is really there
}

TEST(SacAgentTest, AnNStepDiscountReplacesGammaInTheBootstrap) {
  // y = R + discount (1 - done)(min Qbar - alpha D): discount = gamma is the one-step target,
  // and any other discount scales the same bootstrap term.
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  replay::TransitionBatch b = f.Batch(6, 12, /*done=*/0.0f);
  nn::Rng r1(13), r2(13), r3(13);
  const nn::Matrix one_step = agent->CriticTarget(b, &r1);
  b.discount = nn::Matrix::Constant(1, b.size(), 0.99f);
  EXPECT_EQ(agent->CriticTarget(b, &r2), one_step);
  b.discount(0, 2) = 0.99f * 0.99f * 0.99f;
  const nn::Matrix three_step = agent->CriticTarget(b, &r3);
  const nn::Matrix bootstrap = (one_step - b.reward) / 0.99f;
  EXPECT_NEAR(three_step(0, 2), b.reward(0, 2) + b.discount(0, 2) * bootstrap(0, 2),
              1e-4f * (1 + std::abs(three_step(0, 2))));
  EXPECT_NE(three_step(0, 2), one_step(0, 2));
  EXPECT_EQ(three_step(0, 1), one_step(0, 1));
}

TEST(SacAgentTest, TemperatureMovesTowardsTheTargetDivergence) {
  Fixture f;
  replay::TransitionBatch b = f.Batch(8, 11, 0.0f);
  nn::Rng rng(12);
  // SPiRL at start: D = 0 < target 1, so alpha must fall.
  auto below = f.Agent(proto::SPIRL);
  below->Update(b, &rng);
  EXPECT_LT(below->alpha(), 1.0);
  // SSP with target 0: D > 0, so alpha must rise.
  auto above = f.Agent(proto::SSP_NO_PRIOR, 1.0f, 3, 0.0f);
  above->Update(b, &rng);
  EXPECT_GT(above->alpha(), 1.0);
}

TEST(SacAgentTest, EveryMethodUpdatesWithFiniteLossesAndActsInRange) {
  Fixture f;
  for (proto::SacMethod method :
       {proto::SPIRL, proto::SSP_NO_PRIOR, proto::SSP_ENTROPY, proto::FLAT_SAC}) {
    SCOPED_TRACE(proto::SacMethod_Name(method));
    auto agent = f.Agent(method);
    nn::Rng rng(13);
    replay::TransitionBatch b = f.Batch(8, 14, 0.0f);
    if (method == proto::FLAT_SAC) b.action = rng.UniformMatrix(2, 8, -1, 1);
    for (int i = 0; i < 5; ++i) {
      SacMetrics m = agent->Update(b, &rng);
      EXPECT_TRUE(std::isfinite(m.critic_loss) && std::isfinite(m.policy_loss) &&
                  std::isfinite(m.alpha));
    }
    const float bound = method == proto::FLAT_SAC ? 1.0f : 2.0f;
    nn::Vector a = agent->Act(std::vector<float>(f.spec.dim, 0.3f), &rng, false);
    EXPECT_EQ(a.size(), 2);
    EXPECT_LE(a.cwiseAbs().maxCoeff(), bound);
  }
}

void DecodedActionCritics(proto::SacAgentConfig* c) { c->set_critic_decoded_actions(true); }

TEST(SacAgentTest, DecodedActionCriticsReadTheSkillsActionsAndTheGradientFlowsThroughThem) {
  Fixture f([](proto::SkillModelConfig* m) { m->set_decoder(proto::SkillModelConfig::OPEN_LOOP); });
  auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, DecodedActionCritics);
  nn::Rng rng(5);
  const nn::Matrix z = rng.UniformMatrix(2, 4, -1.5f, 1.5f);
  // z, then the decoder's H = 3 actions of 2 floats each.
  const nn::Matrix obs = rng.NormalMatrix(f.spec.dim, 4);
  const nn::Matrix in = agent->CriticAction(obs, z);
  ASSERT_EQ(in.rows(), 2 + 3 * 2);
  EXPECT_EQ(nn::Matrix(in.topRows(2)), z);
  nn::Tape tape;
  const std::vector<nn::Var> steps = f.skill->decoder().Decode(tape, tape.Constant(z), {});
  for (int t = 0; t < 3; ++t)
    EXPECT_TRUE(nn::Matrix(in.middleRows(2 + 2 * t, 2)).isApprox(steps[t].value())) << t;
  const nn::GradientCheckResult g = nn::CheckGradients(
      [&](nn::Tape& t, const std::vector<nn::Var>& x) { return agent->CriticAction(t, obs, x[0]); },
      {z});
  EXPECT_TRUE(g.ok) << g.worst;
  // Updates run, and the policy's gradient through the decoder leaves the decoder as it was.
  nn::ParameterList decoder = f.skill->decoder().Parameters();
  std::vector<nn::Matrix> before;
  for (nn::Parameter* p : decoder) before.push_back(p->value);
  replay::TransitionBatch b = f.Batch(8, 14, 0.0f);
  for (int i = 0; i < 5; ++i) {
    const SacMetrics m = agent->Update(b, &rng);
    EXPECT_TRUE(std::isfinite(m.critic_loss) && std::isfinite(m.policy_loss));
  }
  for (size_t i = 0; i < decoder.size(); ++i) EXPECT_EQ(decoder[i]->value, before[i]) << i;
  EXPECT_EQ(agent->CriticValues(b.obs, b.action).cols(), 8);
  // Without the option the critics read the action alone.
  EXPECT_EQ(f.Agent(proto::SPIRL)->CriticAction(obs, z), z);
}

TEST(SacAgentTest, DecodedActionCriticsNeedASkillMethodAndAnOpenLoopDecoder) {
  proto::SacAgentConfig c;
  c.set_critic_decoded_actions(true);
  config::ConfigErrors errors;
  c.set_method(proto::FLAT_SAC);
  config::ResolveSacAgentConfig(&c, errors);
  Fixture f;
  auto flat = SacAgent::Create(c, f.spec, 2, nullptr, 1);
  ASSERT_FALSE(flat.ok());
  EXPECT_NE(flat.status().message().find("applies to the skill methods"), std::string::npos)
      << flat.status().ToString();
  proto::SkillModelConfig m;
  m.set_horizon(3);
  m.set_latent_dim(2);
  m.set_hidden(8);
  m.set_decoder(proto::SkillModelConfig::CLOSED_LOOP);
  model::ResolveSkillModelConfig(&m, "maze", errors);
  nn::Rng rng(1);
  model::SkillModel closed(
      m, model::SkillModelDims{.action_dim = 2, .prior_input_dim = 6, .decoder_state_dim = 6},
      &rng);
  c.set_method(proto::SPIRL);
  auto refused = SacAgent::Create(c, f.spec, 2, &closed, 1);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("open-loop skill decoder"), std::string::npos)
      << refused.status().ToString();
}

// Moves every policy weight by N(0, scale^2) noise from `seed`, so that pi differs from the
// prior (the same way for agents built alike).
void PerturbPolicy(SacAgent& agent, uint64_t seed, float scale) {
  nn::Rng rng(seed);
  for (nn::Parameter* p : agent.PolicyParameters())
    p->value += scale * rng.NormalMatrix(p->value.rows(), p->value.cols());
}

void Analytic(proto::SacAgentConfig* c) { c->set_kl_estimate(proto::KL_ANALYTIC); }

TEST(SacAgentTest, AnalyticKlIsTheMeanOfTheSampledEstimate) {
  Fixture f;
  const nn::Matrix obs = nn::Rng(20).NormalMatrix(f.spec.dim, 6);
  for (proto::SacMethod method : {proto::SPIRL, proto::SSP_NO_PRIOR}) {
    SCOPED_TRACE(proto::SacMethod_Name(method));
    auto analytic = f.Agent(method, 1.0f, 3, std::nullopt, Analytic);
    auto sampled = f.Agent(method, 1.0f, 3, std::nullopt,
                           [](proto::SacAgentConfig* c) { c->set_kl_samples(1000); });
    PerturbPolicy(*analytic, 21, 0.3f);
    PerturbPolicy(*sampled, 21, 0.3f);
    nn::Rng r1(22), r2(23);
    const nn::Matrix exact = analytic->Divergence(obs, &r1);
    nn::Matrix mean = nn::Matrix::Zero(1, obs.cols());
    for (int i = 0; i < 20; ++i) mean += sampled->Divergence(obs, &r2) / 20.0f;  // 20,000 draws
    EXPECT_GT(exact.minCoeff(), 0.05f);  // pi really differs from the prior
    EXPECT_TRUE(mean.isApprox(exact, 0.03f)) << mean << "\nvs analytic\n" << exact;
  }
}

TEST(SacAgentTest, AnalyticKlIsNoiselessAndNeverNegativeWhereTheSampledOneIsNot) {
  Fixture f;
  const nn::Matrix obs = nn::Rng(24).NormalMatrix(f.spec.dim, 200);
  auto analytic = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, Analytic);
  auto sampled = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt,
                         [](proto::SacAgentConfig* c) { c->set_kl_samples(1); });
  PerturbPolicy(*analytic, 25, 0.05f);
  PerturbPolicy(*sampled, 25, 0.05f);
  nn::Rng r1(26), r2(27);
  const nn::Matrix a1 = analytic->Divergence(obs, &r1), a2 = analytic->Divergence(obs, &r2);
  EXPECT_EQ(a1, a2);
  EXPECT_GE(a1.minCoeff(), 0.0f);
  // The one-sample estimate of the same small KL is negative for many states: in a critic
  // target, -alpha D then adds value that no reward pays.
  const nn::Matrix s = sampled->Divergence(obs, &r1);
  EXPECT_LT(s.minCoeff(), -a1.mean()) << "mean KL " << a1.mean();
  EXPECT_GT((s.array() < 0).count(), 20);
}

TEST(SacAgentTest, AnalyticKlNeedsAGaussianPriorAndAKlMethod) {
  Fixture f;
  proto::SacAgentConfig c;
  c.set_method(proto::FLAT_SAC);
  c.set_kl_estimate(proto::KL_ANALYTIC);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  auto flat = SacAgent::Create(c, f.spec, 2, nullptr, 1);
  ASSERT_FALSE(flat.ok());
  EXPECT_NE(flat.status().message().find("KL_ANALYTIC"), std::string::npos);
  // A mixture prior.
  proto::SkillModelConfig m = f.skill->config();
  m.set_prior(proto::SkillModelConfig::GMM);
  nn::Rng rng(1);
  model::SkillModel gmm(m, model::SkillModelDims{.action_dim = 2, .prior_input_dim = 6}, &rng);
  c.set_method(proto::SPIRL);
  auto spirl = SacAgent::Create(c, f.spec, 2, &gmm, 1);
  ASSERT_FALSE(spirl.ok());
  EXPECT_NE(spirl.status().message().find("Gaussian mixture"), std::string::npos)
      << spirl.status().ToString();
}

TEST(SacAgentTest, WithAMixturePriorThePolicyIsFittedToItsHeaviestComponent) {
  Fixture f;
  proto::SkillModelConfig m = f.skill->config();
  m.set_prior(proto::SkillModelConfig::GMM);
  m.set_gmm_components(3);
  nn::Rng init(1);
  model::SkillModel gmm(m, model::SkillModelDims{.action_dim = 2, .prior_input_dim = 6}, &init);
  nn::Tape stats;
  for (int i = 0; i < 20; ++i)
    gmm.prior().Forward(stats, stats.Constant(init.NormalMatrix(6, 32) * 2.0f), true);
  auto make = [&](std::optional<uint32_t> steps) {
    proto::SacAgentConfig c;
    c.set_method(proto::SPIRL);
    c.add_critic_hidden(16);
    c.set_batch_size(32);
    if (steps) c.set_mixture_prior_fit_steps(*steps);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    EXPECT_TRUE(errors.ok());
    auto agent = SacAgent::Create(c, f.spec, 2, &gmm, 3);
    EXPECT_TRUE(agent.ok()) << agent.status().ToString();
    return std::move(agent).value();
  };
  auto fitted = make(std::nullopt), unfitted = make(0u);
  ASSERT_TRUE(fitted->HasMixturePrior());
  EXPECT_EQ(fitted->MixturePriorFitSteps(), 2000);
  EXPECT_EQ(unfitted->MixturePriorFitSteps(), 0);
  EXPECT_FALSE(f.Agent(proto::SPIRL)->HasMixturePrior());  // a Gaussian prior is copied
  EXPECT_EQ(f.Agent(proto::SPIRL)->MixturePriorFitSteps(), 0);

  nn::Rng rng(5);
  const nn::Matrix states = rng.NormalMatrix(f.spec.dim, 256);
  const nn::Matrix held_out = rng.NormalMatrix(f.spec.dim, 64);
  // The prior's mode on held-out states, as `spirl evaluate --prior` acts (deterministic).
  nn::Tape tape;
  const nn::Matrix mode =
      gmm.prior().Forward(tape, tape.Constant(fitted->policy().PriorInput(held_out)), false).Mode();
  auto error_to_mode = [&](SacAgent& a) {
    nn::Tape t;
    return (a.policy().Forward(t, held_out).mean.value() - mode).squaredNorm() / mode.size();
  };
  const double before = error_to_mode(*fitted);
  const double loss = fitted->FitPolicyToPriorMode(states, &rng);
  const double after = error_to_mode(*fitted);
  EXPECT_EQ(unfitted->FitPolicyToPriorMode(states, &rng), 0.0);
  EXPECT_NEAR(error_to_mode(*unfitted), before, 1e-9);  // 0 steps: untouched
  EXPECT_LT(loss, 0.1)
      << "training error of the fit (the heaviest component switches between states)";
  EXPECT_LT(after, 0.25 * before) << "before " << before << " after " << after;
  // The warm-up's actions are the prior's samples, squashed like the policy's: inside +-2.
  nn::Rng act(6);
  const nn::Vector a =
      fitted->ActWithPrior(std::span<const float>(held_out.col(0).data(), held_out.rows()), &act);
  ASSERT_EQ(a.size(), 2);
  EXPECT_LE(a.cwiseAbs().maxCoeff(), 2.0f);
}

// A mixture prior of 3 components with pretrained-like BatchNorm statistics (Fixture's skill
// model with a GMM head), and SPIRL agents on it with agent.mixture_policy.
struct MixtureFixture {
  Fixture f{[](proto::SkillModelConfig* c) {
    c->set_prior(proto::SkillModelConfig::GMM);
    c->set_gmm_components(3);
  }};
  std::unique_ptr<SacAgent> Agent(const std::function<void(proto::SacAgentConfig*)>& edit = {}) {
    return f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      c->set_mixture_policy(true);
      c->set_batch_size(32);
      if (edit) edit(c);
    });
  }
  // The prior's distribution on full observations.
  model::PriorDistribution Prior(nn::Tape& tape, SacAgent& agent, const nn::Matrix& obs) {
    return f.skill->prior().Forward(tape, tape.Constant(agent.policy().PriorInput(obs)), false);
  }
};

// With agent.mixture_policy the policy is the mixture prior itself at the start: the same
// density everywhere, D = 0 exactly, the prior's mode as its deterministic skill, and no fit.
TEST(SacAgentTest, AMixturePolicyStartsAsTheMixturePriorItself) {
  MixtureFixture m;
  auto agent = m.Agent();
  ASSERT_TRUE(agent->policy().is_mixture());
  EXPECT_EQ(agent->MixturePriorFitSteps(), 0);  // nothing to fit: the prior is copied whole
  nn::Rng rng(4);
  const nn::Matrix obs = rng.NormalMatrix(m.f.spec.dim, 16);
  nn::Tape tape;
  const model::PriorDistribution prior = m.Prior(tape, *agent, obs);
  const model::PriorDistribution pi = agent->policy().ForwardDistribution(tape, obs);
  ASSERT_FALSE(pi.is_gaussian());
  EXPECT_EQ(pi.mixture().num_components(), 3);
  const nn::Var z = tape.Constant(rng.NormalMatrix(2, 16) * 2.0f);
  EXPECT_TRUE(pi.LogProb(z).value().isApprox(prior.LogProb(z).value(), 1e-5f));
  EXPECT_LT(agent->Divergence(obs, &rng).cwiseAbs().maxCoeff(), 1e-5f);
  const std::span<const float> o(obs.col(0).data(), obs.rows());
  const nn::Vector mode = prior.Mode().col(0);
  const nn::Vector expected = 2.0f * mode.array().tanh();  // the reference's squash
  const nn::Vector z_det = agent->Act(o, &rng, /*deterministic=*/true);
  EXPECT_TRUE(z_det.isApprox(expected, 1e-5f)) << z_det << "\nvs\n" << expected;
}

// D(s) = sum_k w_k (log pi(u_k) - log p(u_k)) with u_k ~ component k is an unbiased estimate
// of KL(pi || prior): its mean over many draws matches a plain Monte-Carlo KL from samples
// of the whole mixture, once the policy differs from the prior.
TEST(SacAgentTest, AMixturePolicysDivergenceEstimatesItsKlToThePrior) {
  MixtureFixture m;
  auto agent = m.Agent();
  nn::Rng rng(7);
  for (nn::Parameter* p : agent->policy().Parameters())
    p->value += 0.3f * rng.NormalMatrix(p->value.rows(), p->value.cols());
  const nn::Matrix state = rng.NormalMatrix(m.f.spec.dim, 1);
  const int draws = 20000;
  const nn::Matrix states = state.replicate(1, draws);
  const double stratified = agent->Divergence(states, &rng).mean();
  nn::Tape tape;
  const model::PriorDistribution pi = agent->policy().ForwardDistribution(tape, states);
  const model::PriorDistribution prior = m.Prior(tape, *agent, states);
  const nn::Var z = pi.Sample(tape, &rng);
  const double monte_carlo = nn::Sub(pi.LogProb(z), prior.LogProb(z)).value().mean();
  EXPECT_GT(monte_carlo, 0.05) << "the perturbed policy should differ from the prior";
  EXPECT_NEAR(stratified, monte_carlo, 0.05 * monte_carlo + 0.02)
      << "stratified " << stratified << " Monte Carlo " << monte_carlo;
}

// The expectation over components: per state j, sum_k w[k, j] v[0, k B + j], and its gradient
// (to the weights and to the values) checked against finite differences.
TEST(SacAgentTest, TheExpectationOverComponentsWeighsEachComponentsBlockOfTheBatch) {
  nn::Tape tape;
  nn::Matrix w(2, 3), v(1, 6);
  w << 0.2f, 0.5f, 1.0f, 0.8f, 0.5f, 0.0f;
  v << 1.0f, 2.0f, 3.0f, 10.0f, 20.0f, 30.0f;
  const nn::Matrix got =
      SacAgent::WeightedOverComponents(tape.Constant(w), tape.Constant(v)).value();
  nn::Matrix want(1, 3);
  want << 0.2f * 1 + 0.8f * 10, 0.5f * 2 + 0.5f * 20, 1.0f * 3 + 0.0f * 30;
  EXPECT_TRUE(got.isApprox(want)) << got;
  nn::Rng rng(2);
  const nn::GradientCheckResult check = nn::CheckGradients(
      [](nn::Tape&, const std::vector<nn::Var>& in) {
        return SacAgent::WeightedOverComponents(in[0], in[1]);
      },
      {rng.UniformMatrix(3, 4, 0, 1), rng.NormalMatrix(1, 12)});
  EXPECT_TRUE(check.ok) << check.worst;
}

// RL reweights the mixture towards what pays: with a reward equal to the executed skill's
// first coordinate (one-step episodes), updates raise the policy's expected first coordinate,
// with the KL to the prior held near its target.
TEST(SacAgentTest, AMixturePolicyLearnsTowardsTheSkillsThatPay) {
  MixtureFixture m;
  auto agent = m.Agent([](proto::SacAgentConfig* c) { c->set_target_divergence(0.5f); });
  nn::Rng rng(11);
  const nn::Matrix held_out = rng.NormalMatrix(m.f.spec.dim, 64);
  auto mean_first = [&](SacAgent& a) {
    nn::Rng act(3);
    double sum = 0;
    for (int rep = 0; rep < 20; ++rep) sum += a.policy().Act(held_out, &act, false).row(0).mean();
    return sum / 20;
  };
  auto weights_and_means = [&](SacAgent& a) {  // K x B weights, K x B first coordinates
    nn::Tape t;
    const model::PriorDistribution dist = a.policy().ForwardDistribution(t, held_out);
    const nn::GaussianMixture& pi = dist.mixture();
    nn::Matrix firsts(pi.num_components(), held_out.cols());
    for (int k = 0; k < pi.num_components(); ++k)
      firsts.row(k) = pi.components[k].mean.value().row(0);
    return std::pair{nn::Matrix(pi.LogWeights().value().array().exp()), firsts};
  };
  const double before = mean_first(*agent);
  const nn::Matrix weights_before = weights_and_means(*agent).first;
  SacMetrics last;
  for (int step = 0; step < 600; ++step) {
    replay::TransitionBatch b = m.f.Batch(32, 100 + step, 1.0f);  // done: Q = r
    b.reward = b.action.row(0);
    last = agent->Update(b, &rng);
  }
  const double after = mean_first(*agent);
  EXPECT_GT(after, before + 0.3) << "before " << before << " after " << after;
  // Not only the components' means move: the weights shift to the component that pays most.
  const auto [weights_after, firsts] = weights_and_means(*agent);
  double best_before = 0, best_after = 0;
  for (Eigen::Index j = 0; j < held_out.cols(); ++j) {
    Eigen::Index best;
    firsts.col(j).maxCoeff(&best);
    best_before += weights_before(best, j) / held_out.cols();
    best_after += weights_after(best, j) / held_out.cols();
  }
  EXPECT_GT(best_after, best_before + 0.05)
      << "weight of the best-paying component: before " << best_before << " after " << best_after;
  EXPECT_TRUE(std::isfinite(last.policy_loss) && std::isfinite(last.critic_loss));
  EXPECT_LT(last.divergence, 5.0) << "the KL should stay near its target of 0.5";
}

// mixture_policy is for SPIRL with a mixture prior and the sampled KL; each misuse is named.
TEST(SacAgentTest, AMixturePolicyNeedsSpirlAMixturePriorAndTheSampledKl) {
  auto resolve = [](proto::SacMethod method, proto::KlEstimate kl) {
    proto::SacAgentConfig c;
    c.set_method(method);
    c.set_mixture_policy(true);
    c.set_kl_estimate(kl);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    return errors.ToStatus().ToString();
  };
  EXPECT_EQ(resolve(proto::SPIRL, proto::KL_SAMPLED), "OK");
  EXPECT_NE(resolve(proto::SSP_ENTROPY, proto::KL_SAMPLED).find("mixture_policy"),
            std::string::npos);
  EXPECT_NE(resolve(proto::FLAT_PRIOR, proto::KL_SAMPLED).find("mixture_policy"),
            std::string::npos);
  EXPECT_NE(resolve(proto::SPIRL, proto::KL_ANALYTIC).find("mixture_policy"), std::string::npos);
  Fixture f;  // a Gaussian prior
  proto::SacAgentConfig c;
  c.set_method(proto::SPIRL);
  c.set_mixture_policy(true);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  auto agent = SacAgent::Create(c, f.spec, 2, f.skill.get(), 1);
  ASSERT_FALSE(agent.ok());
  EXPECT_NE(agent.status().message().find("mixture_policy"), std::string::npos)
      << agent.status().ToString();
}

// critic_prior_log_prob: the critics' action input ends with log p(z | s) / dim(z) of the
// frozen prior (clamped to +-kl_clamp), for a Gaussian and a mixture prior, with its gradient
// in z; the updates run with it, for a Gaussian and a mixture policy; other methods refuse it.
TEST(SacAgentTest, PriorLogProbCriticsReadThePriorsDensityOfTheSkill) {
  auto prior_log_prob = [](proto::SacAgentConfig* c) {
    c->set_critic_prior_log_prob(true);
    c->set_kl_clamp(6.0f);
  };
  for (bool mixture : {false, true}) {
    SCOPED_TRACE(mixture ? "mixture" : "gaussian");
    MixtureFixture m;
    Fixture gaussian;
    Fixture& f = mixture ? m.f : gaussian;
    auto agent = mixture ? m.Agent(prior_log_prob)
                         : f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, prior_log_prob);
    nn::Rng rng(8);
    const nn::Matrix obs = rng.NormalMatrix(f.spec.dim, 6);
    nn::Matrix z = rng.UniformMatrix(2, 6, -1.5f, 1.5f);
    z.col(5).setConstant(40.0f);  // far outside the prior: log p is clamped at -6
    const nn::Matrix in = agent->CriticAction(obs, z);
    ASSERT_EQ(in.rows(), 2 + 1);
    EXPECT_EQ(nn::Matrix(in.topRows(2)), z);
    nn::Tape tape;
    const nn::Matrix log_p =
        f.skill->prior()
            .Forward(tape, tape.Constant(agent->policy().PriorInput(obs)), false)
            .LogProb(tape.Constant(z))
            .value();
    for (int j = 0; j < 5; ++j) {
      EXPECT_NEAR(in(2, j), std::clamp(log_p(0, j), -6.0f, 6.0f) / 2.0f, 1e-5f) << j;
      EXPECT_GT(log_p(0, j), -6.0f) << "the check needs unclamped columns";
    }
    EXPECT_FLOAT_EQ(in(2, 5), -3.0f);
    const nn::GradientCheckResult g = nn::CheckGradients(
        [&](nn::Tape& t, const std::vector<nn::Var>& x) {
          return agent->CriticAction(t, nn::Matrix(obs.leftCols(5)), x[0]);
        },
        {nn::Matrix(z.leftCols(5))});
    EXPECT_TRUE(g.ok) << g.worst;
    replay::TransitionBatch b = f.Batch(8, 14, 0.0f);
    for (int i = 0; i < 3; ++i) {
      const SacMetrics metrics = agent->Update(b, &rng);
      EXPECT_TRUE(std::isfinite(metrics.critic_loss) && std::isfinite(metrics.policy_loss));
    }
    EXPECT_EQ(agent->CriticValues(b.obs, b.action).cols(), 8);
  }
  for (proto::SacMethod method : {proto::FLAT_PRIOR, proto::SSP_NO_PRIOR, proto::FLAT_SAC}) {
    EXPECT_NE(testing::AgentConfigErrors(
                  method, [](proto::SacAgentConfig* c) { c->set_critic_prior_log_prob(true); })
                  .find("critic_prior_log_prob"),
              std::string::npos)
        << proto::SacMethod_Name(method);
  }
}

// agent.policy_init_temperature t: the policy starts as its prior with every Gaussian's std
// times t and nothing else changed. A Gaussian prior's copy then has the closed-form KL
// sum_d (-log t + t^2 / 2 - 1/2); a mixture policy keeps the prior's means and weights; a
// Gaussian policy of a mixture prior is fitted to the heaviest component's log-std + log t.
TEST(SacAgentTest, ThePolicyInitTemperatureScalesThePriorsStdsAndNothingElse) {
  const float t = 0.5f;
  auto sharpened = [&](proto::SacAgentConfig* c) { c->set_policy_init_temperature(t); };
  nn::Rng rng(9);
  const nn::Matrix obs = rng.NormalMatrix(8, 16);
  {
    Fixture f;  // Gaussian prior: the copied head, checked by the analytic KL
    auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      sharpened(c);
      Analytic(c);
    });
    nn::Tape tape;
    const nn::DiagGaussian pi = agent->policy().Forward(tape, obs);
    const nn::DiagGaussian prior =
        f.skill->prior()
            .Forward(tape, tape.Constant(agent->policy().PriorInput(obs)), false)
            .gaussian();
    EXPECT_TRUE(pi.mean.value().isApprox(prior.mean.value(), 1e-5f));
    EXPECT_TRUE(pi.log_std.value().isApprox(nn::Matrix(prior.log_std.value().array() + std::log(t)),
                                            1e-5f));
    const double kl = 2.0 * (-std::log(t) + 0.5 * t * t - 0.5);  // 2 latent dims
    proto::SacAgentConfig start;
    start.set_policy_init_temperature(t);
    EXPECT_NEAR(config::PolicyInitKl(start, 2), kl, 1e-6);
    const nn::Matrix d = agent->Divergence(obs, &rng);
    EXPECT_NEAR(d.minCoeff(), kl, 1e-4);
    EXPECT_NEAR(d.maxCoeff(), kl, 1e-4);
  }
  {
    MixtureFixture m;  // a mixture policy: every component sharpened, weights kept
    auto agent = m.Agent(sharpened);
    nn::Tape tape;
    const nn::GaussianMixture pi = agent->policy().ForwardDistribution(tape, obs).mixture();
    const nn::GaussianMixture prior = m.Prior(tape, *agent, obs).mixture();
    EXPECT_TRUE(pi.logits.value().isApprox(prior.logits.value(), 1e-5f));
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(pi.components[k].mean.value().isApprox(prior.components[k].mean.value(), 1e-5f));
      EXPECT_TRUE(pi.components[k].log_std.value().isApprox(
          nn::Matrix(prior.components[k].log_std.value().array() + std::log(t)), 1e-5f));
    }
    EXPECT_GT(agent->Divergence(obs, &rng).mean(), 0.2);
  }
  {
    Fixture f([](proto::SkillModelConfig* c) {  // a Gaussian policy fitted to a mixture prior
      c->set_prior(proto::SkillModelConfig::GMM);
      c->set_gmm_components(3);
    });
    auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, sharpened);
    const nn::Matrix states = rng.NormalMatrix(f.spec.dim, 256);
    agent->FitPolicyToPriorMode(states, &rng);
    nn::Tape tape;
    const nn::Matrix mode_log_std =
        f.skill->prior()
            .Forward(tape, tape.Constant(agent->policy().PriorInput(obs)), false)
            .ModeComponent()
            .log_std;
    const nn::Matrix fitted = agent->policy().Forward(tape, obs).log_std.value();
    const double to_sharpened = (fitted.array() - mode_log_std.array() - std::log(t)).abs().mean();
    const double to_prior = (fitted - mode_log_std).cwiseAbs().mean();
    EXPECT_LT(to_sharpened, 0.5 * to_prior) << to_sharpened << " vs " << to_prior;
  }
  auto resolve = [](proto::SacMethod method, float temperature) {
    return testing::AgentConfigErrors(
        method, [&](proto::SacAgentConfig* c) { c->set_policy_init_temperature(temperature); });
  };
  EXPECT_EQ(resolve(proto::SPIRL, 1.0f), "OK");
  EXPECT_EQ(resolve(proto::FLAT_PRIOR, 0.3f), "OK");
  for (float bad : {0.0f, -0.5f, 1.5f})
    EXPECT_NE(resolve(proto::SPIRL, bad).find("policy_init_temperature"), std::string::npos) << bad;
  for (proto::SacMethod method : {proto::SSP_NO_PRIOR, proto::SSP_ENTROPY, proto::FLAT_SAC}) {
    EXPECT_NE(resolve(method, 0.5f).find("policy_init_temperature"), std::string::npos)
        << proto::SacMethod_Name(method);
  }
}

// agent.policy_spread_from_prior: whatever the policy's weights, its components' log-stds are
// the prior's at the same states plus log(policy_init_temperature); its means and weights are
// its own, and updates leave the spread where it is. It needs mixture_policy.
TEST(SacAgentTest, ASpreadFromThePriorKeepsThePolicysStdsAtThePriorsTempered) {
  MixtureFixture m;
  auto agent = m.Agent([](proto::SacAgentConfig* c) {
    c->set_policy_spread_from_prior(true);
    c->set_policy_init_temperature(0.5f);
  });
  nn::Rng rng(12);
  for (nn::Parameter* p : agent->policy().Parameters())
    p->value += 0.3f * rng.NormalMatrix(p->value.rows(), p->value.cols());
  replay::TransitionBatch b = m.f.Batch(32, 15, 0.0f);
  for (int i = 0; i < 3; ++i) agent->Update(b, &rng);
  const nn::Matrix obs = rng.NormalMatrix(m.f.spec.dim, 16);
  nn::Tape tape;
  const nn::GaussianMixture pi = agent->policy().ForwardDistribution(tape, obs).mixture();
  const nn::GaussianMixture prior = m.Prior(tape, *agent, obs).mixture();
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(pi.components[k].log_std.value().isApprox(
        nn::Matrix(prior.components[k].log_std.value().array() + std::log(0.5f)), 1e-5f))
        << k;
    EXPECT_FALSE(pi.components[k].mean.value().isApprox(prior.components[k].mean.value(), 1e-2f))
        << "the perturbed policy's means are its own";
  }
  EXPECT_FALSE(pi.logits.value().isApprox(prior.logits.value(), 1e-2f));
  // Without the option the same perturbation moves the log-stds too.
  auto free_spread = m.Agent();
  for (nn::Parameter* p : free_spread->policy().Parameters())
    p->value += 0.3f * rng.NormalMatrix(p->value.rows(), p->value.cols());
  const nn::GaussianMixture own = free_spread->policy().ForwardDistribution(tape, obs).mixture();
  EXPECT_FALSE(
      own.components[0].log_std.value().isApprox(prior.components[0].log_std.value(), 1e-2f));
  EXPECT_NE(
      testing::AgentConfigErrors(
          proto::SPIRL, [](proto::SacAgentConfig* c) { c->set_policy_spread_from_prior(true); })
          .find("policy_spread_from_prior"),
      std::string::npos);
}

// agent.policy_update_delay: the first updates move the critics only; the policy and alpha
// stay bit for bit until the delay has passed.
TEST(SacAgentTest, APolicyUpdateDelayTrainsTheCriticsAloneFirst) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL, 1.0f, 3, 2.0f,
                       [](proto::SacAgentConfig* c) { c->set_policy_update_delay(2); });
  EXPECT_FALSE(agent->PolicyUpdates(0));
  EXPECT_FALSE(agent->PolicyUpdates(1));
  EXPECT_TRUE(agent->PolicyUpdates(2));
  EXPECT_TRUE(f.Agent(proto::SPIRL)->PolicyUpdates(0));  // no delay by default
  auto values = [](nn::ParameterList params) {
    std::vector<nn::Matrix> v;
    for (nn::Parameter* p : params) v.push_back(p->value);
    return v;
  };
  nn::Rng rng(3);
  const replay::TransitionBatch b = f.Batch(8, 21, 0.0f);
  const std::vector<nn::Matrix> policy = values(agent->policy().Parameters());
  const nn::Matrix q_before = agent->CriticValues(b.obs, b.action);
  const double alpha = agent->alpha();
  for (int64_t u = 0; u < 2; ++u) agent->Update(b, &rng, agent->PolicyUpdates(u));
  EXPECT_EQ(values(agent->policy().Parameters()), policy);
  EXPECT_EQ(agent->alpha(), alpha);
  EXPECT_FALSE(agent->CriticValues(b.obs, b.action).isApprox(q_before, 1e-4f));
  agent->Update(b, &rng, agent->PolicyUpdates(2));
  EXPECT_NE(values(agent->policy().Parameters()), policy);
  EXPECT_NE(agent->alpha(), alpha);
}

// agent.policy_learning_rate: Adam's first step moves each parameter by about its learning
// rate, so the policy's first update is a tenth as large with a tenth of the rate, and the
// critics' is the same.
TEST(SacAgentTest, ThePolicysOwnLearningRateScalesOnlyThePolicysSteps) {
  Fixture f;
  auto step = [&](std::optional<float> policy_lr) {
    auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      c->set_learning_rate(1e-3f);
      if (policy_lr) c->set_policy_learning_rate(*policy_lr);
    });
    std::vector<nn::Matrix> policy, critics;
    for (nn::Parameter* p : agent->policy().Parameters()) policy.push_back(p->value);
    const replay::TransitionBatch b = f.Batch(8, 22, 0.0f);
    const nn::Matrix q = agent->CriticValues(b.obs, b.action);
    nn::Rng rng(4);
    agent->Update(b, &rng);
    double moved = 0.0;
    size_t i = 0;
    for (nn::Parameter* p : agent->policy().Parameters())
      moved = std::max(moved, static_cast<double>((p->value - policy[i++]).cwiseAbs().maxCoeff()));
    return std::pair{moved, (agent->CriticValues(b.obs, b.action) - q).cwiseAbs().maxCoeff()};
  };
  const auto [shared, shared_q] = step(std::nullopt);
  const auto [slow, slow_q] = step(1e-4f);
  EXPECT_NEAR(shared, 1e-3, 2e-4);
  EXPECT_NEAR(slow, 1e-4, 2e-5);
  EXPECT_NEAR(slow_q, shared_q, 1e-4 * shared_q) << "the critics' step does not change";
  EXPECT_NE(testing::AgentConfigErrors(
                proto::SPIRL, [](proto::SacAgentConfig* c) { c->set_policy_learning_rate(0.0f); })
                .find("policy_learning_rate"),
            std::string::npos);
}

// agent.policy_critic_pessimism k: the policy's loss E[alpha D - Q_k] with Q_k = mean(Q0, Q1) -
// k |Q0 - Q1| / 2 rises by (k - 1) / 2 E|Q0 - Q1| over SAC's min (the same samples: the same
// seed), so L(3) - L(1) = 2 (L(1) - L(0)); k = 1 set is the unset update bit for bit.
TEST(SacAgentTest, ThePolicysCriticPessimismPenalisesTheCriticsDisagreement) {
  Fixture f;
  const replay::TransitionBatch b = f.Batch(8, 23, 0.0f);
  auto losses = [&](std::optional<float> pessimism, int updates) {
    auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      if (pessimism) c->set_policy_critic_pessimism(*pessimism);
    });
    nn::Rng rng(5);
    std::vector<double> out;
    for (int i = 0; i < updates; ++i) {
      const SacMetrics m = agent->Update(b, &rng);
      out.push_back(m.policy_loss);
      out.push_back(m.critic_loss);
    }
    return out;
  };
  EXPECT_EQ(losses(1.0f, 5), losses(std::nullopt, 5));
  const double l0 = losses(0.0f, 1)[0], l1 = losses(1.0f, 1)[0], l3 = losses(3.0f, 1)[0];
  EXPECT_GT(l1 - l0, 1e-4) << "the fresh critics disagree";
  EXPECT_NEAR(l3 - l1, 2.0 * (l1 - l0), 1e-3 * std::abs(l1 - l0) + 1e-5);
  for (float bad : {-0.5f, 10.5f, std::nanf("")}) {
    EXPECT_NE(
        testing::AgentConfigErrors(
            proto::SPIRL, [&](proto::SacAgentConfig* c) { c->set_policy_critic_pessimism(bad); })
            .find("policy_critic_pessimism: must be in [0, 10]"),
        std::string::npos)
        << bad;
  }
}

// agent.num_critics: 2 spelled out is the default bit for bit; above 2 every critic is fitted,
// the target is the min of a drawn pair (REDQ), and the policy's value is linear in k.
TEST(SacAgentTest, TwoCriticsSpelledOutAreTheDefaultBitForBit) {
  Fixture f;
  auto run = [&](bool spelled_out) {
    auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      if (spelled_out) c->set_num_critics(2);
    });
    EXPECT_EQ(agent->num_critics(), 2);
    nn::Rng rng(6);
    std::vector<double> out;
    for (int i = 0; i < 5; ++i) {
      const SacMetrics m = agent->Update(f.Batch(8, 30 + static_cast<uint64_t>(i), 0.0f), &rng);
      out.insert(out.end(), {m.policy_loss, m.critic_loss, m.q_min, m.q_max});
    }
    return out;
  };
  EXPECT_EQ(run(true), run(false));
}

TEST(SacAgentTest, ACriticEnsembleFitsEveryCriticAndTargetsTheMinOfADrawnPair) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt,
                       [](proto::SacAgentConfig* c) { c->set_num_critics(4); });
  ASSERT_EQ(agent->num_critics(), 4);
  const replay::TransitionBatch b = f.Batch(8, 24, 0.0f);
  const nn::Matrix before = agent->CriticValues(b.obs, b.action);
  ASSERT_EQ(before.rows(), 4);
  // Pairs: two different critics, every one of the 6 drawn.
  nn::Rng draw(7);
  std::set<std::pair<int, int>> seen;
  for (int i = 0; i < 500; ++i) {
    const auto [a, c] = agent->DrawTargetPair(&draw);
    ASSERT_NE(a, c);
    ASSERT_TRUE(a >= 0 && a < 4 && c >= 0 && c < 4) << a << " " << c;
    seen.insert({std::min(a, c), std::max(a, c)});
  }
  EXPECT_EQ(seen.size(), 6u);
  // For one a' (the same rng seed), the target from a pair is the min over the pair: per state,
  // the 3 pairs holding the lowest target critic give the lowest target, the others more.
  std::vector<nn::Matrix> y;
  for (int a = 0; a < 4; ++a) {
    for (int c = a + 1; c < 4; ++c) {
      nn::Rng rng(8);
      y.push_back(agent->CriticTarget(b, &rng, {a, c}));
    }
  }
  for (int j = 0; j < 8; ++j) {
    float lowest = y[0](0, j);
    for (const nn::Matrix& yi : y) lowest = std::min(lowest, yi(0, j));
    int at_lowest = 0;
    for (const nn::Matrix& yi : y) at_lowest += yi(0, j) == lowest ? 1 : 0;
    EXPECT_EQ(at_lowest, 3) << "state " << j;  // 6 if the pair were ignored
  }
  // One update moves every critic.
  nn::Rng rng(9);
  agent->Update(b, &rng);
  const nn::Matrix after = agent->CriticValues(b.obs, b.action);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT((after.row(i) - before.row(i)).cwiseAbs().maxCoeff(), 1e-6f) << "critic " << i;
  }
  // Two critics draw no pair: the rng is untouched.
  auto pair_agent = f.Agent(proto::SPIRL);
  nn::Rng r1(10), r2(10);
  EXPECT_EQ(pair_agent->DrawTargetPair(&r1), std::make_pair(0, 1));
  EXPECT_EQ(r1.UniformInt(0, 1000000), r2.UniformInt(0, 1000000));
}

TEST(SacAgentTest, AnEnsemblesPolicyValueIsItsMeanLessKSdsAndItsSizeIsChecked) {
  Fixture f;
  const replay::TransitionBatch b = f.Batch(8, 25, 0.0f);
  auto policy_loss = [&](float pessimism) {
    auto agent = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      c->set_num_critics(5);
      c->set_policy_critic_pessimism(pessimism);
    });
    nn::Rng rng(5);
    return agent->Update(b, &rng).policy_loss;
  };
  // The first update's policy loss is E[alpha D - (mean - k sd)]: linear in k, rising with it.
  const double l0 = policy_loss(0.0f), l1 = policy_loss(1.0f), l3 = policy_loss(3.0f);
  EXPECT_GT(l1 - l0, 1e-4) << "the fresh critics disagree";
  EXPECT_NEAR(l3 - l1, 2.0 * (l1 - l0), 1e-3 * std::abs(l1 - l0) + 1e-5);
  for (uint32_t bad : {0u, 1u, 11u}) {
    EXPECT_NE(testing::AgentConfigErrors(proto::SPIRL,
                                         [&](proto::SacAgentConfig* c) { c->set_num_critics(bad); })
                  .find("num_critics: must be in [2, 10]"),
              std::string::npos)
        << bad;
  }
}

// An entropy method's soft Q has no lower bound, so its targets are never clipped: asking for
// it is refused by name rather than ignored.
TEST(SacAgentTest, ClipQTargetIsRefusedForTheEntropyMethods) {
  Fixture f;
  for (proto::SacMethod method : {proto::FLAT_SAC, proto::SSP_ENTROPY}) {
    proto::SacAgentConfig c;
    c.set_method(method);
    c.set_clip_q_target(true);
    config::ConfigErrors errors;
    config::ResolveSacAgentConfig(&c, errors);
    model::SkillModel* skill = method == proto::FLAT_SAC ? nullptr : f.skill.get();
    auto agent = SacAgent::Create(c, f.spec, 2, skill, 1);
    ASSERT_FALSE(agent.ok()) << proto::SacMethod_Name(method);
    EXPECT_NE(agent.status().message().find("clip_q_target"), std::string::npos)
        << agent.status().ToString();
    EXPECT_NE(agent.status().message().find(proto::SacMethod_Name(method)), std::string::npos)
        << agent.status().ToString();
    c.set_clip_q_target(false);
    EXPECT_TRUE(SacAgent::Create(c, f.spec, 2, skill, 1).ok()) << proto::SacMethod_Name(method);
  }
}

TEST(SacAgentTest, ClippedCriticTargetsStayInsideTheQBounds) {
  Fixture f;
  auto clipped = f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt,
                         [](proto::SacAgentConfig* c) { c->set_clip_q_target(true); });
  auto plain = f.Agent(proto::SPIRL);
  for (SacAgent* a : {clipped.get(), plain.get()}) a->SetQBounds(QBounds{-1.0f, 4.0f});
  replay::TransitionBatch b = f.Batch(8, 28, 0.0f);
  b.reward.setConstant(100.0f);
  nn::Rng r1(29), r2(29);
  EXPECT_LE(clipped->CriticTarget(b, &r1).maxCoeff(), 4.0f);
  EXPECT_GT(plain->CriticTarget(b, &r2).minCoeff(), 4.0f);  // the unclipped target is not
  b.reward.setConstant(-1e6f);
  const double soft_low = clipped->SoftQLow();  // -1 - alpha kl_clamp / (1 - gamma)
  EXPECT_NEAR(soft_low, -1.0 - 100.0 / (1.0 - 0.99), 1e-2);
  EXPECT_GE(clipped->CriticTarget(b, &r1).minCoeff(), soft_low - 1e-3);
}

TEST(SacAgentTest, AlphaStaysAtOrBelowAlphaMax) {
  Fixture f;
  replay::TransitionBatch b = f.Batch(8, 30, 0.0f);
  // SSP with target 0: D > 0, so alpha rises every update.
  auto capped = f.Agent(proto::SSP_NO_PRIOR, 1.0f, 3, 0.0f,
                        [](proto::SacAgentConfig* c) { c->set_alpha_max(1.02f); });
  auto free = f.Agent(proto::SSP_NO_PRIOR, 1.0f, 3, 0.0f);
  nn::Rng r1(31), r2(31);
  for (int i = 0; i < 200; ++i) {
    capped->Update(b, &r1);
    free->Update(b, &r2);
    ASSERT_LE(capped->alpha(), 1.02 * (1 + 1e-6));
  }
  EXPECT_GT(free->alpha(), 1.02);
  EXPECT_NEAR(capped->alpha(), 1.02, 1e-4);
}

TEST(SacAgentTest, UpdateReportsQsRangeAndOutOfBoundsOnlyWithBounds) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  replay::TransitionBatch b = f.Batch(8, 32, 0.0f);
  nn::Rng rng(33);
  SacMetrics m = agent->Update(b, &rng);
  EXPECT_LE(m.q_min, m.q);
  EXPECT_GE(m.q_max, m.q);
  EXPECT_GE(m.target_q_max, m.target_q);
  EXPECT_FALSE(agent->OutOfBounds(m));        // no bounds set
  agent->SetQBounds(QBounds{-0.01f, 0.01f});  // margin 0.01: Q of a fresh critic leaves it
  EXPECT_TRUE(agent->OutOfBounds(m)) << m.q_min << " " << m.q_max;
  m.q_max = std::nan("");
  agent->SetQBounds(QBounds{-1e9f, 1e9f});
  EXPECT_TRUE(agent->OutOfBounds(m));  // a non-finite Q is always out
}

// An entropy method's soft Q has no lower bound, but no policy's entropy bonus pays more than
// the uniform policy's: OutOfBounds checks its Q against that ceiling, from above only.
TEST(SacAgentTest, EntropyMethodsAreOutOfBoundsOnlyAboveTheirSoftCeiling) {
  Fixture f;
  const double horizon = 1.0 / (1.0 - static_cast<double>(0.99f));  // 1 / (1 - gamma)
  auto sac = f.Agent(proto::FLAT_SAC, 0.5f);
  sac->SetQBounds(QBounds{-1.0f, 4.0f});  // margin 2.5
  // 2 actions in [-1, 1]: the largest entropy is 2 log 2; alpha 0.5 (the initial one).
  const double ceiling = 4.0 + 0.5 * 2.0 * std::log(2.0) * horizon;
  EXPECT_NEAR(sac->SoftQHigh(), ceiling, 1e-3 * ceiling);
  SacMetrics m;
  m.q_min = -1e6;  // far below the rewards' low: an entropy bonus allows it
  m.q_max = ceiling + 2.5 - 0.1;
  EXPECT_FALSE(sac->OutOfBounds(m));
  m.q_max = ceiling + 2.5 + 0.1;
  EXPECT_TRUE(sac->OutOfBounds(m));
  m.q_max = std::nan("");
  EXPECT_TRUE(sac->OutOfBounds(m));
  // Skills 2 tanh(u) in [-2, 2]^nz: nz log 4.
  auto ssp = f.Agent(proto::SSP_ENTROPY, 0.5f);
  ssp->SetQBounds(QBounds{-1.0f, 4.0f});
  const double ssp_ceiling = 4.0 + 0.5 * ssp->action_dim() * std::log(4.0) * horizon;
  EXPECT_NEAR(ssp->SoftQHigh(), ssp_ceiling, 1e-3 * ssp_ceiling);
  // A KL method keeps the rewards' high (its divergence cost only lowers the soft value).
  auto spirl = f.Agent(proto::SPIRL);
  spirl->SetQBounds(QBounds{-1.0f, 4.0f});
  EXPECT_DOUBLE_EQ(spirl->SoftQHigh(), 4.0);
  // The ceiling rises with alpha above its initial value.
  auto rising = f.Agent(proto::FLAT_SAC, 0.5f, 3, /*target=*/-100.0f);  // alpha rises
  rising->SetQBounds(QBounds{-1.0f, 4.0f});
  nn::Rng rng(41);
  for (int i = 0; i < 20; ++i) rising->Update(f.Batch(8, 42 + i, 0.0f), &rng);
  ASSERT_GT(rising->alpha(), 0.5);
  EXPECT_NEAR(rising->SoftQHigh(), 4.0 + rising->alpha() * 2.0 * std::log(2.0) * horizon,
              1e-3 * rising->SoftQHigh());
}

// The amplifier behind kitchen seed 1's blow-up (alpha 0.08 -> 353 while Q went to 6,400):
// the sampled KL's noise enters the critics' targets multiplied by alpha, so the targets'
// spread grows with alpha; the analytic KL adds none (what is left is the spread of the
// sampled next action a', which alpha does not scale). (A whole blow-up was not reproduced
// at this scale: at a large fixed alpha the toy policy simply returns to the prior.)
TEST(SacAgentTest, TheSampledKlsNoiseInTheCriticTargetGrowsWithAlphaTheAnalyticKlsDoesNot) {
  Fixture f;
  const replay::TransitionBatch b = f.Batch(8, 34, 0.0f);
  // Spread of y over 200 draws of the target's noise, averaged over the batch.
  auto spread = [&](proto::KlEstimate estimate, float alpha) {
    auto agent = f.Agent(proto::SPIRL, alpha, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
      c->set_kl_estimate(estimate);
      c->set_kl_samples(1);
    });
    PerturbPolicy(*agent, 35, 0.05f);
    nn::Rng rng(36);
    nn::Matrix sum = nn::Matrix::Zero(1, 8), sum_sq = nn::Matrix::Zero(1, 8);
    for (int i = 0; i < 200; ++i) {
      const nn::Matrix y = agent->CriticTarget(b, &rng);
      sum += y;
      sum_sq += y.cwiseProduct(y);
    }
    const nn::Matrix mean = sum / 200.0f;
    return static_cast<double>(
        (sum_sq / 200.0f - mean.cwiseProduct(mean)).cwiseMax(0.0f).cwiseSqrt().mean());
  };
  const double sampled_1 = spread(proto::KL_SAMPLED, 1.0f),
               sampled_100 = spread(proto::KL_SAMPLED, 100.0f),
               analytic_1 = spread(proto::KL_ANALYTIC, 1.0f),
               analytic_100 = spread(proto::KL_ANALYTIC, 100.0f);
  GTEST_LOG_(INFO) << "target spread, alpha 1 / 100: sampled " << sampled_1 << " / " << sampled_100
                   << ", analytic " << analytic_1 << " / " << analytic_100;
  EXPECT_GT(sampled_100, 30.0 * sampled_1);  // ~ alpha x the estimate's spread
  EXPECT_LT(analytic_100, 2.0 * analytic_1 + 1e-3);
  EXPECT_LT(analytic_100, 0.1 * sampled_100);
}

TEST(QHealthMonitorTest, WarnsOncePerWindowAndIsExhaustedAfterPatienceUpdatesInARow) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  agent->SetQBounds(QBounds{-1.0f, 4.0f});
  QHealthMonitor monitor;
  SacMetrics inside, outside;
  inside.q_min = -0.5;
  inside.q_max = 3.0;
  outside.q_min = 1.0;
  outside.q_max = 6400.0;
  EXPECT_FALSE(monitor.Record(*agent, inside, 0).has_value());
  std::optional<std::string> warning = monitor.Record(*agent, outside, 1);
  ASSERT_TRUE(warning.has_value());
  EXPECT_NE(warning->find("6400"), std::string::npos) << *warning;
  EXPECT_NE(warning->find("[-1, 4]"), std::string::npos) << *warning;
  for (int64_t i = 2; i < QHealthMonitor::kPatience; ++i) {
    EXPECT_FALSE(monitor.Record(*agent, outside, i).has_value());  // once per window
  }
  EXPECT_FALSE(monitor.exhausted());  // kPatience - 1 in a row so far
  monitor.Record(*agent, outside, QHealthMonitor::kPatience);
  EXPECT_TRUE(monitor.exhausted());
  EXPECT_NE(monitor.StopMessage().find("1000 updates in a row"), std::string::npos)
      << monitor.StopMessage();
  EXPECT_EQ(monitor.out_of_bounds_updates(), QHealthMonitor::kPatience);
  EXPECT_DOUBLE_EQ(monitor.q_min(), -0.5);
  EXPECT_DOUBLE_EQ(monitor.q_max(), 6400.0);
  monitor.Record(*agent, inside, 2000);  // one healthy update resets the run
  EXPECT_FALSE(monitor.exhausted());
  monitor.NewWindow();
  EXPECT_TRUE(std::isnan(monitor.q_max()));
  EXPECT_TRUE(monitor.Record(*agent, outside, 2001).has_value());  // warns again
}

// The update reports where the KL's prior is sharp: a prior whose std is clamped below 0.01
// (log_std_max -6) is sharp in every entry of the batch; the default prior in none.
TEST(SacAgentTest, TheUpdateReportsTheShareOfTheBatchWhereThePriorIsSharp) {
  Fixture sharp([](proto::SkillModelConfig* c) {
    c->set_log_std_min(-10.0f);
    c->set_log_std_max(-6.0f);
  });
  Fixture broad;
  nn::Rng rng(21);
  for (proto::SacMethod method : {proto::SPIRL, proto::SSP_NO_PRIOR}) {
    SCOPED_TRACE(proto::SacMethod_Name(method));
    const SacMetrics m = sharp.Agent(method)->Update(sharp.Batch(8, 22, 0.0f), &rng);
    // SSP_NO_PRIOR's KL is to N(0, I), not to the pretrained prior.
    EXPECT_DOUBLE_EQ(m.prior_sharp_fraction, method == proto::SPIRL ? 1.0 : 0.0);
  }
  const SacMetrics m = broad.Agent(proto::SPIRL)->Update(broad.Batch(8, 22, 0.0f), &rng);
  EXPECT_DOUBLE_EQ(m.prior_sharp_fraction, 0.0);
}

TEST(QHealthMonitorTest, SaysOncePerRunThatThePriorIsSharpAfterAnyQWarning) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  agent->SetQBounds(QBounds{-1.0f, 4.0f});
  QHealthMonitor monitor;
  SacMetrics m;
  m.q_max = 3.0;
  m.prior_sharp_fraction = 0.01;  // 1%: not yet
  EXPECT_FALSE(monitor.Record(*agent, m, 0).has_value());
  m.q_max = 6400.0;  // Q out of bounds as well: its warning comes first
  m.prior_sharp_fraction = 0.5;
  std::optional<std::string> warning = monitor.Record(*agent, m, 1);
  ASSERT_TRUE(warning.has_value());
  EXPECT_NE(warning->find("6400"), std::string::npos) << *warning;
  warning = monitor.Record(*agent, m, 2);
  ASSERT_TRUE(warning.has_value());
  EXPECT_NE(warning->find("update 2: the prior's std is below 0.01 in 50%"), std::string::npos)
      << *warning;
  EXPECT_NE(warning->find("model.log_std_min"), std::string::npos) << *warning;
  EXPECT_FALSE(monitor.Record(*agent, m, 3).has_value());
  monitor.NewWindow();
  m.q_max = 3.0;
  EXPECT_FALSE(monitor.Record(*agent, m, 4).has_value());  // once per run, not per window
}

// Sum of |value| x (index + 1) over every checkpoint tensor: a fingerprint of the whole state.
double Fingerprint(SacAgent& agent) {
  double sum = 0;
  for (const io::NamedTensor& t : agent.CheckpointTensors()) {
    const nn::Matrix& m = *t.value;
    for (Eigen::Index i = 0; i < m.size(); ++i)
      sum += std::abs(static_cast<double>(m.data()[i])) * static_cast<double>(i + 1);
  }
  return sum;
}

TEST(SacAgentTest, TwoThreadsGiveTheSameUpdatesBitForBit) {
  Fixture f;
  // SPIRL with 3 critics: an odd ensemble splits 1 and 2 over the threads.
  for (int variant = 0; variant < 3; ++variant) {
    const proto::SacMethod method = variant == 1 ? proto::FLAT_SAC : proto::SPIRL;
    const int critics = variant == 2 ? 3 : 2;
    SCOPED_TRACE(proto::SacMethod_Name(method) + " with " + std::to_string(critics) + " critics");
    auto edit = [&](proto::SacAgentConfig* c) {
      if (critics != 2) c->set_num_critics(critics);
    };
    auto one = f.Agent(method, 1.0f, 3, std::nullopt, edit),
         two = f.Agent(method, 1.0f, 3, std::nullopt, edit);
    ASSERT_TRUE(two->SetThreads(2).ok());
    EXPECT_EQ(two->threads(), 2);
    EXPECT_FALSE(two->SetThreads(3).ok());
    nn::Rng r1(40), r2(40);
    for (int i = 0; i < 30; ++i) {
      replay::TransitionBatch b = f.Batch(8, 200 + static_cast<uint64_t>(i), 0.0f);
      if (method == proto::FLAT_SAC) b.action = nn::Rng(300 + i).UniformMatrix(2, 8, -1, 1);
      const SacMetrics a = one->Update(b, &r1), c = two->Update(b, &r2);
      ASSERT_EQ(a.critic_loss, c.critic_loss) << "update " << i;
      ASSERT_EQ(a.policy_loss, c.policy_loss) << "update " << i;
      ASSERT_EQ(a.q_max, c.q_max) << "update " << i;
    }
    std::vector<io::NamedTensor> x = one->CheckpointTensors(), y = two->CheckpointTensors();
    ASSERT_EQ(x.size(), y.size());
    for (size_t i = 0; i < x.size(); ++i) EXPECT_EQ(*x[i].value, *y[i].value) << x[i].name;
    GTEST_LOG_(INFO) << proto::SacMethod_Name(method)
                     << " state fingerprint after 30 updates: " << std::setprecision(17)
                     << Fingerprint(*one);
  }
}

// The frozen prior's outputs come from PriorOutputCache; the cache's size (here none, or 4
// slots that states keep taking from each other, or the default) must not change a bit.
TEST(SacAgentTest, ThePriorCacheChangesNoNumber) {
  Fixture f;
  for (proto::KlEstimate kl : {proto::KL_SAMPLED, proto::KL_ANALYTIC}) {
    SCOPED_TRACE(proto::KlEstimate_Name(kl));
    std::vector<std::unique_ptr<SacAgent>> agents;
    for (int entries : {0, 4, -1}) {
      agents.push_back(f.Agent(proto::SPIRL, 1.0f, 3, std::nullopt, [&](proto::SacAgentConfig* c) {
        c->set_kl_estimate(kl);
        if (entries >= 0) c->set_prior_cache_entries(static_cast<uint32_t>(entries));
      }));
    }
    ASSERT_NE(agents[0]->prior_cache(), nullptr);
    EXPECT_EQ(agents[2]->prior_cache()->entries(), 1 << 18);
    // Batches drawn from a pool of 12 states, so that states repeat within and across batches.
    const replay::TransitionBatch pool = f.Batch(12, 90, 0.0f);
    std::vector<nn::Rng> rngs(agents.size(), nn::Rng(41));
    nn::Rng pick(42);
    for (int i = 0; i < 20; ++i) {
      replay::TransitionBatch b = f.Batch(8, 400 + static_cast<uint64_t>(i), 0.0f);
      for (int j = 0; j < 8; ++j) {
        b.obs.col(j) = pool.obs.col(pick.UniformInt(0, 11));
        b.next_obs.col(j) = pool.obs.col(pick.UniformInt(0, 11));
      }
      SacMetrics m[3];
      for (size_t a = 0; a < agents.size(); ++a) m[a] = agents[a]->Update(b, &rngs[a]);
      for (size_t a = 1; a < agents.size(); ++a) {
        ASSERT_EQ(m[a].critic_loss, m[0].critic_loss) << "update " << i << " agent " << a;
        ASSERT_EQ(m[a].policy_loss, m[0].policy_loss) << "update " << i << " agent " << a;
        ASSERT_EQ(m[a].divergence, m[0].divergence) << "update " << i << " agent " << a;
      }
    }
    EXPECT_EQ(agents[0]->prior_cache()->hits(), 0u);
    EXPECT_GT(agents[1]->prior_cache()->hits(), 0u);
    // 12 distinct states: after the first batches every lookup of the default cache hits.
    EXPECT_GT(agents[2]->prior_cache()->hits(), 10 * agents[2]->prior_cache()->misses());
    std::vector<io::NamedTensor> x = agents[0]->CheckpointTensors(),
                                 y = agents[2]->CheckpointTensors();
    for (size_t i = 0; i < x.size(); ++i) EXPECT_EQ(*x[i].value, *y[i].value) << x[i].name;
  }
  // Progress lines say the hit rate; a fresh agent (no lookups yet) and SSP say nothing.
  auto fresh = f.Agent(proto::SPIRL);
  EXPECT_EQ(PriorCacheLogSuffix(*fresh), "");
  nn::Rng rng(43);
  fresh->Update(f.Batch(8, 44, 0.0f), &rng);
  EXPECT_EQ(PriorCacheLogSuffix(*fresh), "  prior cache 0% hits");  // 16 new states
  EXPECT_EQ(PriorCacheLogSuffix(*f.Agent(proto::SSP_NO_PRIOR)), "");
  // Methods without a prior KL keep no cache.
  EXPECT_EQ(f.Agent(proto::SSP_NO_PRIOR)->prior_cache(), nullptr);
  EXPECT_EQ(f.Agent(proto::FLAT_SAC)->prior_cache(), nullptr);
}

TEST(SacAgentTest, CriticsFitAFixedTargetOverUpdates) {
  Fixture f;
  auto agent = f.Agent(proto::SPIRL);
  replay::TransitionBatch b = f.Batch(8, 15, /*done=*/1.0f);  // y = r: a regression problem
  nn::Rng rng(16);
  const double first = agent->Update(b, &rng).critic_loss;
  double last = first;
  for (int i = 0; i < 300; ++i) last = agent->Update(b, &rng).critic_loss;
  EXPECT_LT(last, 0.1 * first);
}

}  // namespace
}  // namespace spirl::learner

namespace spirl::learner {
namespace {

TEST(FlatPriorTest, AtanhActionsInvertsTanhAndStaysFiniteOnTheBounds) {
  nn::Matrix a(1, 4);
  a << -1.0f, -0.5f, 0.25f, 1.0f;
  const nn::Matrix u = AtanhActions(a);
  EXPECT_TRUE(u.allFinite());
  EXPECT_NEAR(std::tanh(u(0, 1)), -0.5f, 1e-6);
  EXPECT_NEAR(std::tanh(u(0, 2)), 0.25f, 1e-6);
  EXPECT_NEAR(std::tanh(u(0, 3)), 0.999f, 1e-6);
}

TEST(SacAgentTest, FlatPriorMethodsNeedAFlatPrior) {
  ObsSpec spec;
  spec.Add("position", 2);
  proto::SacAgentConfig c;
  c.set_method(proto::FLAT_PRIOR);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  auto agent = SacAgent::Create(c, spec, 2, nullptr, 1);
  ASSERT_FALSE(agent.ok());
  EXPECT_NE(agent.status().message().find("flat prior"), std::string::npos)
      << agent.status().ToString();
}

}  // namespace
}  // namespace spirl::learner

namespace spirl::learner {
namespace {

TEST(SacAgentTest, FlatSacTemperatureFallsWhileTheEntropyIsAboveMinusTheActionDim) {
  // D = log pi = -entropy, tuned towards +dim (SAC's target entropy -dim). A fresh policy is
  // broad (entropy near its tanh maximum dim * log 2), so D < dim and alpha must fall; with
  // the sign of the target flipped it would rise without bound.
  ObsSpec spec;
  spec.Add("position", 2);
  proto::SacAgentConfig c;
  c.set_method(proto::FLAT_SAC);
  c.add_critic_hidden(8);
  c.add_flat_policy_hidden(8);
  c.set_batch_size(16);
  config::ConfigErrors errors;
  config::ResolveSacAgentConfig(&c, errors);
  auto agent = SacAgent::Create(c, spec, 2, nullptr, 1);
  ASSERT_TRUE(agent.ok()) << agent.status().ToString();
  nn::Rng rng(2);
  replay::TransitionBatch b{rng.NormalMatrix(2, 16), rng.UniformMatrix(2, 16, -1, 1),
                            rng.UniformMatrix(1, 16, 0, 1), rng.NormalMatrix(2, 16),
                            nn::Matrix::Zero(1, 16)};
  double alpha = 1.0;
  for (int i = 0; i < 20; ++i) {
    SacMetrics m = (*agent)->Update(b, &rng);
    EXPECT_LT(m.divergence, 2.0);  // still broad
    EXPECT_LT(m.alpha, alpha);
    alpha = m.alpha;
  }
}

}  // namespace
}  // namespace spirl::learner
