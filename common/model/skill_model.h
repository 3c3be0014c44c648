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

// Encoder + decoder + prior, with names "encoder/...", "decoder/...", "prior/...".
class SkillModel : public nn::Module {
 public:
  SkillModel(const proto::SkillModelConfig& config, const SkillModelDims& dims, nn::Rng* rng);

  // training: BatchNorm in batch-statistics mode; noise draws the posterior samples.
  SkillLosses Loss(nn::Tape& tape, const SkillBatch& batch, float beta, nn::Rng* noise,
                   bool training);

  void CollectParameters(nn::ParameterList* out) override;
  void CollectBuffers(nn::ParameterList* out) override;

  const proto::SkillModelConfig& config() const { return config_; }
  const SkillModelDims& dims() const { return dims_; }
  SkillEncoder& encoder() { return encoder_; }
  SkillDecoder& decoder() { return *decoder_; }
  SkillPriorNet& prior() { return prior_; }

 private:
  proto::SkillModelConfig config_;
  SkillModelDims dims_;
  SkillEncoder encoder_;
  std::unique_ptr<SkillDecoder> decoder_;
  SkillPriorNet prior_;
};

}  // namespace spirl::model
