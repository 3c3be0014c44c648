#pragma once
// SkillModel: the phase-1 model of SPiRL (skill encoder, decoder and state-conditioned prior)
// and its training loss:
//   reconstruction = 0.5 * mean over batch, time and action dims of (a_hat - a)^2
//   kl            = mean over batch and latent dims of KL(q(z|a) || N(0, I))
//   prior_nll     = mean over batch of -log p(z_detached | s_1) (summed over latent dims)
//   total         = reconstruction + beta * kl + prior_nll
// The posterior sample is detached before the prior loss, so no gradient reaches the encoder
// from it.

#include <memory>
#include <string>
#include <vector>

#include "common/model/skill_decoder.h"
#include "common/model/skill_encoder.h"
#include "common/model/skill_prior_net.h"
#include "common/sync/side_thread.h"

namespace spirl::model {

// Sizes a SkillModel needs besides its config.
struct SkillModelDims {
  int action_dim = 0;
  int prior_input_dim = 0;
  int decoder_state_dim = 0;  // closed-loop decoder / encoder state input; 0 for open loop
};

// One training batch of B windows of H steps (features x batch matrices).
struct SkillBatch {
  std::vector<nn::Matrix> actions;         // H matrices, action_dim x B
  std::vector<nn::Matrix> decoder_states;  // H matrices, decoder_state_dim x B (closed loop only)
  nn::Matrix prior_input;                  // prior_input_dim x B, from the first state
  int batch_size() const { return static_cast<int>(prior_input.cols()); }
};

// Loss terms of one batch (1 x 1 Vars); `total` is what is minimised.
struct SkillLosses {
  nn::Var total;
  nn::Var reconstruction;
  nn::Var kl;
  nn::Var prior_nll;
};

// The loss terms' values of one training step.
struct SkillLossValues {
  float total = 0, reconstruction = 0, kl = 0, prior_nll = 0;
};

// Encoder + decoder + prior, with names "encoder/...", "decoder/...", "prior/...".
class SkillModel : public nn::Module {
 public:
  SkillModel(const proto::SkillModelConfig& config, const SkillModelDims& dims, nn::Rng* rng);

  // training: BatchNorm in batch-statistics mode; noise draws the posterior samples.
  SkillLosses Loss(nn::Tape& tape, const SkillBatch& batch, float beta, nn::Rng* noise,
                   bool training);
  // One training step's loss values, and its gradients added to the parameters' grads:
  // bit for bit what Loss(training = true) and Backward(total) give. The prior's part (its
  // forward pass on the detached posterior sample, and its backward pass) runs on a tape of
  // its own, on `side` beside the encoder's and decoder's when given, else after them; the
  // two parts share no parameter and no gradient.
  SkillLossValues LossAndBackward(const SkillBatch& batch, float beta, nn::Rng* noise,
                                  SideThread* side);

  // The posterior q(z | window) of each of the batch's windows (latent_dim x B).
  nn::DiagGaussian Posterior(nn::Tape& tape, const SkillBatch& batch);

  void CollectParameters(nn::ParameterList* out) override;
  void CollectBuffers(nn::ParameterList* out) override;

  const proto::SkillModelConfig& config() const { return config_; }
  const SkillModelDims& dims() const { return dims_; }
  SkillEncoder& encoder() { return encoder_; }
  SkillDecoder& decoder() { return *decoder_; }
  SkillPriorNet& prior() { return prior_; }

 private:
  // The batch's actions (and closed-loop states) as constants on `tape`, and the encoder's
  // inputs built from them.
  std::vector<nn::Var> ActionsAndEncoderInputs(nn::Tape& tape, const SkillBatch& batch,
                                               std::vector<nn::Var>* actions,
                                               std::vector<nn::Var>* states) const;
  static nn::Var ReconstructionLoss(const std::vector<nn::Var>& decoded,
                                    const std::vector<nn::Var>& actions);
  nn::Var KlLoss(const nn::DiagGaussian& posterior) const;
  nn::Var PriorNll(nn::Tape& tape, const SkillBatch& batch, const nn::Var& z_detached,
                   bool training);

  proto::SkillModelConfig config_;
  SkillModelDims dims_;
  SkillEncoder encoder_;
  std::unique_ptr<SkillDecoder> decoder_;
  SkillPriorNet prior_;
};

}  // namespace spirl::model
