#pragma once
// SkillExecutor: runs a trained skill decoder in an environment, one skill every H steps,
// for whoever picks the skills (the prior in prior-rollout, the SAC policy later). It owns
// the observation selectors that turn an env observation into prior / decoder inputs.
// Not thread-safe: one executor per thread.

#include <span>
#include <vector>

#include "common/model/skill_model.h"
#include "common/obs/obs_spec.h"
#include "common/status.h"

namespace spirl::model {

// Decodes skills into actions for one environment at a time.
class SkillExecutor {
 public:
  // Checks that `spec`'s parts give the model's prior and decoder input sizes (InvalidArgument
  // naming the part lists otherwise).
  static StatusOr<SkillExecutor> Create(SkillModel* model, const ObsSpec& spec);

  // Prior input features of a full observation.
  nn::Vector PriorInput(std::span<const float> obs) const;
  // z ~ p(z | s) (stochastic) or its mode, for one observation.
  nn::Vector SamplePrior(std::span<const float> obs, nn::Rng* rng, bool deterministic) const;
  // `count` samples z ~ p(z | s) for one observation (nz x count), one prior pass: the same
  // draws as `count` stochastic SamplePrior calls on `rng`.
  nn::Matrix SamplePriorColumns(std::span<const float> obs, int count, nn::Rng* rng) const;
  // Starts executing skill z (nz floats).
  void Begin(const nn::Vector& z);
  // The action for step t of the current skill (t < H); `obs` is the current observation
  // (used by closed-loop decoders only).
  nn::Vector Action(int t, std::span<const float> obs);
  int horizon() const { return static_cast<int>(model_->config().horizon()); }
  int latent_dim() const { return static_cast<int>(model_->config().latent_dim()); }

 private:
  SkillExecutor(SkillModel* model, ObsSelector prior, ObsSelector decoder)
      : model_(model), prior_(std::move(prior)), decoder_(std::move(decoder)) {}
  SkillModel* model_;
  ObsSelector prior_;
  ObsSelector decoder_;
  nn::Vector z_;
  std::vector<nn::Vector> open_loop_actions_;
};

}  // namespace spirl::model
