#include "common/model/skill_executor.h"

#include "common/nn/distributions/diag_gaussian.h"

namespace spirl::model {
namespace {
std::vector<std::string> ExecutorPartNames(
    const google::protobuf::RepeatedPtrField<std::string>& names) {
  return {names.begin(), names.end()};
}
}  // namespace

StatusOr<SkillExecutor> SkillExecutor::Create(SkillModel* model, const ObsSpec& spec) {
  const auto& c = model->config();
  SPIRL_ASSIGN_OR_RETURN(ObsSelector prior,
                         ObsSelector::Create(spec, ExecutorPartNames(c.prior_obs_parts())));
  SPIRL_ASSIGN_OR_RETURN(ObsSelector decoder,
                         ObsSelector::Create(spec, ExecutorPartNames(c.decoder_obs_parts())));
  if (prior.dim() != model->dims().prior_input_dim) {
    return InvalidArgumentError("the environment's prior input (" + prior.spec().ToString() +
                                ") has " + std::to_string(prior.dim()) +
                                " dims, the skill model expects " +
                                std::to_string(model->dims().prior_input_dim));
  }
  if (model->decoder().closed_loop() && decoder.dim() != model->dims().decoder_state_dim) {
    return InvalidArgumentError("the environment's decoder input has " +
                                std::to_string(decoder.dim()) + " dims, the skill model expects " +
                                std::to_string(model->dims().decoder_state_dim));
  }
  return SkillExecutor(model, std::move(prior), std::move(decoder));
}

nn::Vector SkillExecutor::PriorInput(std::span<const float> obs) const {
  nn::Vector s(prior_.dim());
  prior_.Apply(obs, std::span<float>(s.data(), s.size()));
  return s;
}

nn::Vector SkillExecutor::SamplePrior(std::span<const float> obs, nn::Rng* rng,
                                      bool deterministic) const {
  nn::Tape tape;
  PriorDistribution p =
      model_->prior().Forward(tape, tape.Constant(PriorInput(obs)), /*training=*/false);
  if (deterministic) return p.Mode().col(0);
  return p.Sample(tape, rng).value().col(0);
}

nn::Matrix SkillExecutor::SamplePriorColumns(std::span<const float> obs, int count,
                                             nn::Rng* rng) const {
  nn::Tape tape;
  PriorDistribution p =
      model_->prior().Forward(tape, tape.Constant(PriorInput(obs)), /*training=*/false);
  nn::Matrix z(latent_dim(), count);
  for (int i = 0; i < count; ++i) z.col(i) = p.Sample(tape, rng).value().col(0);
  return z;
}

void SkillExecutor::Begin(const nn::Vector& z) {
  z_ = z;
  open_loop_actions_.clear();
  if (model_->decoder().closed_loop()) return;
  nn::Tape tape;
  for (const nn::Var& a : model_->decoder().Decode(tape, tape.Constant(z), {})) {
    open_loop_actions_.push_back(a.value().col(0));
  }
}

nn::Vector SkillExecutor::Action(int t, std::span<const float> obs) {
  if (!model_->decoder().closed_loop()) return open_loop_actions_.at(t);
  nn::Vector s(decoder_.dim());
  decoder_.Apply(obs, std::span<float>(s.data(), s.size()));
  nn::Tape tape;
  auto& decoder = static_cast<ClosedLoopDecoder&>(model_->decoder());
  return decoder.DecodeStep(tape, tape.Constant(z_), tape.Constant(s)).value().col(0);
}

}  // namespace spirl::model
