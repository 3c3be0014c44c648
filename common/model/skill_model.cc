#include "common/model/skill_model.h"

#include "common/status.h"

namespace spirl::model {

SkillModel::SkillModel(const proto::SkillModelConfig& config, const SkillModelDims& dims,
                       nn::Rng* rng)
    : config_(config),
      dims_(dims),
      encoder_("encoder", config,
               dims.action_dim + (config.decoder() == proto::SkillModelConfig::CLOSED_LOOP
                                      ? dims.decoder_state_dim
                                      : 0),
               rng),
      decoder_(MakeSkillDecoder("decoder", config, dims.decoder_state_dim, dims.action_dim, rng)),
      prior_("prior", config, dims.prior_input_dim, rng) {
  SPIRL_CHECK(dims.action_dim > 0 && dims.prior_input_dim > 0,
              "SkillModel needs action and prior input sizes");
  SPIRL_CHECK(
      config.decoder() != proto::SkillModelConfig::CLOSED_LOOP || dims.decoder_state_dim > 0,
      "closed-loop SkillModel needs decoder_state_dim");
}

SkillLosses SkillModel::Loss(nn::Tape& tape, const SkillBatch& batch, float beta, nn::Rng* noise,
                             bool training) {
  const int horizon = static_cast<int>(config_.horizon());
  SPIRL_CHECK(static_cast<int>(batch.actions.size()) == horizon,
              "batch has the wrong number of steps");
  const bool closed_loop = decoder_->closed_loop();
  SPIRL_CHECK(!closed_loop || static_cast<int>(batch.decoder_states.size()) == horizon,
              "closed-loop batch needs H decoder states");

  std::vector<nn::Var> actions, states, encoder_inputs;
  for (int t = 0; t < horizon; ++t) {
    actions.push_back(tape.Constant(batch.actions[t]));
    if (closed_loop) {
      states.push_back(tape.Constant(batch.decoder_states[t]));
      encoder_inputs.push_back(nn::ConcatRows({actions.back(), states.back()}));
    } else {
      encoder_inputs.push_back(actions.back());
    }
  }

  nn::DiagGaussian posterior = encoder_.Forward(tape, encoder_inputs);
  nn::Var z = posterior.Sample(tape, noise);
  std::vector<nn::Var> decoded = decoder_->Decode(tape, z, states);

  SkillLosses losses;
  losses.reconstruction =
      nn::Scale(nn::MseLoss(nn::ConcatRows(decoded), nn::ConcatRows(actions)), 0.5f);
  losses.kl = nn::Scale(nn::Mean(nn::KlToStandardNormal(posterior)),
                        1.0f / static_cast<float>(config_.latent_dim()));
  PriorDistribution prior = prior_.Forward(tape, tape.Constant(batch.prior_input), training);
  losses.prior_nll = nn::Neg(nn::Mean(prior.LogProb(nn::StopGradient(z))));
  losses.total =
      nn::Add(nn::Add(losses.reconstruction, nn::Scale(losses.kl, beta)), losses.prior_nll);
  return losses;
}

void SkillModel::CollectParameters(nn::ParameterList* out) {
  encoder_.CollectParameters(out);
  decoder_->CollectParameters(out);
  prior_.CollectParameters(out);
}

void SkillModel::CollectBuffers(nn::ParameterList* out) {
  encoder_.CollectBuffers(out);
  decoder_->CollectBuffers(out);
  prior_.CollectBuffers(out);
}

}  // namespace spirl::model
