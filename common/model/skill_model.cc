#include "common/model/skill_model.h"

#include "common/nn/ops.h"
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

std::vector<nn::Var> SkillModel::ActionsAndEncoderInputs(nn::Tape& tape, const SkillBatch& batch,
                                                         std::vector<nn::Var>* actions,
                                                         std::vector<nn::Var>* states) const {
  const int horizon = static_cast<int>(config_.horizon());
  SPIRL_CHECK(static_cast<int>(batch.actions.size()) == horizon,
              "batch has the wrong number of steps");
  const bool closed_loop = decoder_->closed_loop();
  SPIRL_CHECK(!closed_loop || static_cast<int>(batch.decoder_states.size()) == horizon,
              "closed-loop batch needs H decoder states");
  std::vector<nn::Var> encoder_inputs;
  for (int t = 0; t < horizon; ++t) {
    actions->push_back(tape.Constant(batch.actions[t]));
    if (closed_loop) {
      states->push_back(tape.Constant(batch.decoder_states[t]));
      encoder_inputs.push_back(nn::ConcatRows({actions->back(), states->back()}));
    } else {
      encoder_inputs.push_back(actions->back());
    }
  }
  return encoder_inputs;
}

nn::DiagGaussian SkillModel::Posterior(nn::Tape& tape, const SkillBatch& batch) {
  std::vector<nn::Var> actions, states;
  return encoder_.Forward(tape, ActionsAndEncoderInputs(tape, batch, &actions, &states));
}

nn::Var SkillModel::ReconstructionLoss(const std::vector<nn::Var>& decoded,
                                       const std::vector<nn::Var>& actions) {
  return nn::Scale(nn::MseLoss(nn::ConcatRows(decoded), nn::ConcatRows(actions)), 0.5f);
}

nn::Var SkillModel::KlLoss(const nn::DiagGaussian& posterior) const {
  return nn::Scale(nn::Mean(nn::KlToStandardNormal(posterior)),
                   1.0f / static_cast<float>(config_.latent_dim()));
}

nn::Var SkillModel::PriorNll(nn::Tape& tape, const SkillBatch& batch, const nn::Var& z_detached,
                             bool training) {
  PriorDistribution prior = prior_.Forward(tape, tape.Constant(batch.prior_input), training);
  return nn::Neg(nn::Mean(prior.LogProb(z_detached)));
}

SkillLosses SkillModel::Loss(nn::Tape& tape, const SkillBatch& batch, float beta, nn::Rng* noise,
                             bool training) {
  std::vector<nn::Var> actions, states;
  std::vector<nn::Var> encoder_inputs = ActionsAndEncoderInputs(tape, batch, &actions, &states);
  nn::DiagGaussian posterior = encoder_.Forward(tape, encoder_inputs);
  nn::Var z = posterior.Sample(tape, noise);
  std::vector<nn::Var> decoded = decoder_->Decode(tape, z, states);

  SkillLosses losses;
  losses.reconstruction = ReconstructionLoss(decoded, actions);
  losses.kl = KlLoss(posterior);
  losses.prior_nll = PriorNll(tape, batch, nn::StopGradient(z), training);
  losses.total =
      nn::Add(nn::Add(losses.reconstruction, nn::Scale(losses.kl, beta)), losses.prior_nll);
  return losses;
}

SkillLossValues SkillModel::LossAndBackward(const SkillBatch& batch, float beta, nn::Rng* noise,
                                            SideThread* side) {
  nn::Tape tape;
  std::vector<nn::Var> actions, states;
  std::vector<nn::Var> encoder_inputs = ActionsAndEncoderInputs(tape, batch, &actions, &states);
  nn::DiagGaussian posterior = encoder_.Forward(tape, encoder_inputs);
  nn::Var z = posterior.Sample(tape, noise);

  // Copied here: the side thread must not read `tape` while this thread records on it.
  const nn::Matrix z_value = z.value();
  SkillLossValues values;
  // Both halves see the same seed Loss's Backward(total) gives each term: 1 for the prior's
  // NLL and for (reconstruction + beta kl), through the Adds of `total`.
  auto prior_part = [&] {
    nn::Tape prior_tape;
    nn::Var nll = PriorNll(prior_tape, batch, prior_tape.Constant(z_value), /*training=*/true);
    prior_tape.Backward(nll);
    values.prior_nll = nll.scalar();
  };
  auto autoencoder_part = [&] {
    std::vector<nn::Var> decoded = decoder_->Decode(tape, z, states);
    nn::Var reconstruction = ReconstructionLoss(decoded, actions);
    nn::Var kl = KlLoss(posterior);
    nn::Var autoencoder_total = nn::Add(reconstruction, nn::Scale(kl, beta));
    tape.Backward(autoencoder_total);
    values.reconstruction = reconstruction.scalar();
    values.kl = kl.scalar();
    values.total = autoencoder_total.scalar();
  };
  RunPair(side, prior_part, autoencoder_part);
  values.total += values.prior_nll;  // the float sum Loss's `total` computes
  return values;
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
