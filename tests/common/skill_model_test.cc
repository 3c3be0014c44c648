// The skill VAE + prior: loss terms against closed forms, whole-model gradient checks, and
// the detached-posterior property of the prior loss.

#include "common/model/skill_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "common/config/config_errors.h"
#include "common/model/skill_model_config.h"
#include "common/nn/gradient_check.h"

namespace spirl::model {
namespace {

proto::SkillModelConfig TinyConfig(proto::SkillModelConfig::Decoder decoder,
                                   proto::SkillModelConfig::Prior prior) {
  proto::SkillModelConfig c;
  c.set_horizon(3);
  c.set_latent_dim(2);
  c.set_hidden(5);
  c.set_decoder(decoder);
  c.set_prior(prior);
  c.set_gmm_components(2);
  c.set_prior_layers(3);
  c.set_closed_loop_layers(2);
  config::ConfigErrors errors;
  ResolveSkillModelConfig(&c, "test", errors);
  EXPECT_TRUE(errors.ok());
  return c;
}

SkillBatch RandomBatch(const proto::SkillModelConfig& c, const SkillModelDims& dims, int batch,
                       uint64_t seed) {
  nn::Rng rng(seed);
  SkillBatch b;
  for (uint32_t t = 0; t < c.horizon(); ++t) {
    b.actions.push_back(rng.UniformMatrix(dims.action_dim, batch, -1.0f, 1.0f));
    if (dims.decoder_state_dim > 0)
      b.decoder_states.push_back(rng.NormalMatrix(dims.decoder_state_dim, batch));
  }
  b.prior_input = rng.NormalMatrix(dims.prior_input_dim, batch);
  return b;
}

TEST(SkillModelConfigTest, ResolvesReferenceDefaults) {
  proto::SkillModelConfig c;
  config::ConfigErrors errors;
  ResolveSkillModelConfig(&c, "maze", errors);
  EXPECT_TRUE(errors.ok());
  EXPECT_EQ(c.horizon(), 10u);
  EXPECT_EQ(c.latent_dim(), 10u);
  EXPECT_EQ(c.hidden(), 128u);
  EXPECT_EQ(c.prior_layers(), 7u);
  EXPECT_EQ(c.decoder(), proto::SkillModelConfig::OPEN_LOOP);
  EXPECT_EQ(c.prior(), proto::SkillModelConfig::GAUSSIAN);
  ASSERT_EQ(c.prior_obs_parts_size(), 2);
  EXPECT_EQ(c.prior_obs_parts(0), "walls");
  EXPECT_FLOAT_EQ(c.log_std_min(), -10.0f);
  EXPECT_FLOAT_EQ(c.log_std_max(), 2.0f);
}

TEST(SkillModelConfigTest, RejectsInvertedLogStdBounds) {
  proto::SkillModelConfig c;
  c.set_log_std_min(3.0f);
  c.set_log_std_max(1.0f);
  config::ConfigErrors errors;
  ResolveSkillModelConfig(&c, "maze", errors.Nested("model"));
  ASSERT_FALSE(errors.ok());
  EXPECT_NE(errors.ToStatus().message().find("model.log_std_min"), std::string::npos);
}

TEST(SkillModelTest, LossTermsMatchClosedFormsOfTheNetworkOutputs) {
  auto c = TinyConfig(proto::SkillModelConfig::OPEN_LOOP, proto::SkillModelConfig::GAUSSIAN);
  SkillModelDims dims{.action_dim = 2, .prior_input_dim = 4};
  nn::Rng rng(1);
  SkillModel model(c, dims, &rng);
  SkillBatch batch = RandomBatch(c, dims, 6, 2);

  nn::Tape tape;
  nn::Rng noise(3);
  SkillLosses losses = model.Loss(tape, batch, /*beta=*/0.01f, &noise, /*training=*/true);

  // Recompute every term from the sub-networks with the same noise.
  nn::Tape check;
  std::vector<nn::Var> actions;
  for (const auto& a : batch.actions) actions.push_back(check.Constant(a));
  nn::DiagGaussian q = model.encoder().Forward(check, actions);
  nn::Rng same_noise(3);
  nn::Var z = q.Sample(check, &same_noise);
  std::vector<nn::Var> decoded = model.decoder().Decode(check, z, {});
  double sq = 0;
  for (int t = 0; t < 3; ++t) sq += (decoded[t].value() - batch.actions[t]).squaredNorm();
  const double reconstruction = 0.5 * sq / (3.0 * 2 * 6);
  double kl = 0;
  const nn::Matrix& mu = q.mean.value();
  const nn::Matrix& ls = q.log_std.value();
  for (int i = 0; i < mu.size(); ++i) {
    const double m = mu.data()[i], l = ls.data()[i];
    kl += 0.5 * (std::exp(2 * l) + m * m - 1.0) - l;
  }
  kl /= (2.0 * 6);  // mean over latent dims and batch
  // The prior in training mode again would update running stats twice; eval its output by
  // hand from a fresh forward in training mode (the batch statistics are the same).
  PriorDistribution p = model.prior().Forward(check, check.Constant(batch.prior_input), true);
  const nn::Matrix& pm = p.gaussian().mean.value();
  const nn::Matrix& pls = p.gaussian().log_std.value();
  double nll = 0;
  for (int i = 0; i < pm.size(); ++i) {
    const double d = (z.value().data()[i] - pm.data()[i]) / std::exp(pls.data()[i]);
    nll += 0.5 * d * d + pls.data()[i] + 0.5 * std::log(2 * M_PI);
  }
  nll /= 6.0;

  EXPECT_NEAR(losses.reconstruction.scalar(), reconstruction, 1e-5);
  EXPECT_NEAR(losses.kl.scalar(), kl, 1e-5);
  EXPECT_NEAR(losses.prior_nll.scalar(), nll, 1e-4);
  EXPECT_NEAR(losses.total.scalar(), reconstruction + 0.01 * kl + nll, 1e-4);
}

TEST(SkillModelTest, PriorLossSendsNoGradientToTheEncoder) {
  auto c = TinyConfig(proto::SkillModelConfig::OPEN_LOOP, proto::SkillModelConfig::GAUSSIAN);
  SkillModelDims dims{.action_dim = 2, .prior_input_dim = 4};
  nn::Rng rng(4);
  SkillModel model(c, dims, &rng);
  nn::ZeroGrads(model.Parameters());
  nn::Tape tape;
  nn::Rng noise(5);
  tape.Backward(model.Loss(tape, RandomBatch(c, dims, 6, 6), 0.01f, &noise, true).prior_nll);
  double encoder_grad = 0, prior_grad = 0;
  for (nn::Parameter* p : model.encoder().Parameters()) encoder_grad += p->grad.squaredNorm();
  for (nn::Parameter* p : model.prior().Parameters()) prior_grad += p->grad.squaredNorm();
  EXPECT_EQ(encoder_grad, 0.0);
  EXPECT_GT(prior_grad, 0.0);
}

TEST(SkillModelTest, ReconstructionAndKlDoTrainTheEncoder) {
  auto c = TinyConfig(proto::SkillModelConfig::OPEN_LOOP, proto::SkillModelConfig::GAUSSIAN);
  SkillModelDims dims{.action_dim = 2, .prior_input_dim = 4};
  nn::Rng rng(4);
  SkillModel model(c, dims, &rng);
  nn::ZeroGrads(model.Parameters());
  nn::Tape tape;
  nn::Rng noise(5);
  tape.Backward(model.Loss(tape, RandomBatch(c, dims, 6, 6), 0.01f, &noise, true).total);
  double encoder_grad = 0;
  for (nn::Parameter* p : model.encoder().Parameters()) encoder_grad += p->grad.squaredNorm();
  EXPECT_GT(encoder_grad, 0.0);
}

struct Variant {
  proto::SkillModelConfig::Decoder decoder;
  proto::SkillModelConfig::Prior prior;
};

class SkillModelGradientTest : public ::testing::TestWithParam<Variant> {};

TEST_P(SkillModelGradientTest, WholeModelGradientsMatchFiniteDifferences) {
  auto c = TinyConfig(GetParam().decoder, GetParam().prior);
  const bool closed = GetParam().decoder == proto::SkillModelConfig::CLOSED_LOOP;
  SkillModelDims dims{.action_dim = 2, .prior_input_dim = 3, .decoder_state_dim = closed ? 3 : 0};
  nn::Rng rng(7);
  SkillModel model(c, dims, &rng);
  SkillBatch batch = RandomBatch(c, dims, 5, 8);
  // The prior loss sees a detached posterior sample, so finite differences of the *total*
  // loss w.r.t. the encoder would include a path that the analytic gradient (rightly) cuts.
  // Check the VAE terms w.r.t. encoder + decoder, and the prior term w.r.t. the prior.
  auto vae_terms = [&](nn::Tape& tape) {
    nn::Rng noise(9);  // the same posterior noise on every evaluation
    SkillLosses l = model.Loss(tape, batch, 0.1f, &noise, /*training=*/true);
    return nn::Add(l.reconstruction, nn::Scale(l.kl, 0.1f));
  };
  nn::ParameterList vae_params = model.encoder().Parameters();
  model.decoder().CollectParameters(&vae_params);
  const nn::GradientCheckOptions options{.step = 1e-3f};
  auto vae_result = nn::CheckParameterGradients(vae_terms, vae_params, options);
  EXPECT_TRUE(vae_result.ok) << vae_result.worst;
  auto prior_term = [&](nn::Tape& tape) {
    nn::Rng noise(9);
    return model.Loss(tape, batch, 0.1f, &noise, /*training=*/true).prior_nll;
  };
  auto prior_result = nn::CheckParameterGradients(prior_term, model.prior().Parameters(), options);
  EXPECT_TRUE(prior_result.ok) << prior_result.worst;
}

// LossAndBackward (the training step's path, the prior's part on a tape of its own) gives what
// Loss + Backward(total) give, bit for bit, on one thread and with the prior's part on a
// side thread: the loss values, every parameter's gradient and the BatchNorm statistics.
TEST_P(SkillModelGradientTest, LossAndBackwardMatchesLossThenBackwardBitForBit) {
  auto c = TinyConfig(GetParam().decoder, GetParam().prior);
  const bool closed = GetParam().decoder == proto::SkillModelConfig::CLOSED_LOOP;
  SkillModelDims dims{.action_dim = 2, .prior_input_dim = 3, .decoder_state_dim = closed ? 3 : 0};
  SkillBatch batch = RandomBatch(c, dims, 7, 11);
  auto make_model = [&] {
    nn::Rng rng(12);
    auto model = std::make_unique<SkillModel>(c, dims, &rng);
    nn::ZeroGrads(model->Parameters());
    return model;
  };
  auto reference = make_model();
  nn::Tape tape;
  nn::Rng reference_noise(13);
  SkillLosses expected = reference->Loss(tape, batch, 0.1f, &reference_noise, /*training=*/true);
  tape.Backward(expected.total);

  SideThread side;
  for (SideThread* thread : {static_cast<SideThread*>(nullptr), &side}) {
    SCOPED_TRACE(thread == nullptr ? "one thread" : "side thread");
    auto model = make_model();
    nn::Rng noise(13);
    const SkillLossValues got = model->LossAndBackward(batch, 0.1f, &noise, thread);
    EXPECT_EQ(got.total, expected.total.scalar());
    EXPECT_EQ(got.reconstruction, expected.reconstruction.scalar());
    EXPECT_EQ(got.kl, expected.kl.scalar());
    EXPECT_EQ(got.prior_nll, expected.prior_nll.scalar());
    nn::ParameterList want = reference->Parameters(), have = model->Parameters();
    ASSERT_EQ(want.size(), have.size());
    for (size_t i = 0; i < want.size(); ++i) {
      ASSERT_GT(want[i]->grad.squaredNorm(), 0.0f) << want[i]->name;  // every part is trained
      EXPECT_EQ(want[i]->grad, have[i]->grad) << want[i]->name;
    }
    nn::ParameterList want_buffers = reference->Buffers(), have_buffers = model->Buffers();
    ASSERT_EQ(want_buffers.size(), have_buffers.size());
    for (size_t i = 0; i < want_buffers.size(); ++i)
      EXPECT_EQ(want_buffers[i]->value, have_buffers[i]->value) << want_buffers[i]->name;
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, SkillModelGradientTest,
                         ::testing::Values(Variant{proto::SkillModelConfig::OPEN_LOOP,
                                                   proto::SkillModelConfig::GAUSSIAN},
                                           Variant{proto::SkillModelConfig::OPEN_LOOP,
                                                   proto::SkillModelConfig::GMM},
                                           Variant{proto::SkillModelConfig::CLOSED_LOOP,
                                                   proto::SkillModelConfig::GAUSSIAN}));

TEST(SkillModelTest, ParameterNamesArePrefixedByPart) {
  auto c = TinyConfig(proto::SkillModelConfig::OPEN_LOOP, proto::SkillModelConfig::GAUSSIAN);
  nn::Rng rng(10);
  SkillModel model(c, SkillModelDims{.action_dim = 2, .prior_input_dim = 4}, &rng);
  for (nn::Parameter* p : model.State()) {
    const bool known = p->name.starts_with("encoder/") || p->name.starts_with("decoder/") ||
                       p->name.starts_with("prior/");
    EXPECT_TRUE(known) << p->name;
  }
  EXPECT_EQ(model.Buffers().size(), 2u * (3 - 1));  // BatchNorm on prior layers 1 and 2
}

}  // namespace
}  // namespace spirl::model
