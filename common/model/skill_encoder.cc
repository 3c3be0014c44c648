#include "common/model/skill_encoder.h"

#include "common/status.h"

namespace spirl::model {
namespace {
constexpr int kBottleneck = 32;  // the reference's nz_enc
}

SkillEncoder::SkillEncoder(const std::string& name, const proto::SkillModelConfig& c, int input_dim,
                           nn::Rng* rng)
    : bounds_{c.log_std_min(), c.log_std_max()},
      input_(nn::JoinName(name, "input"), input_dim, static_cast<int>(c.hidden()), true, rng),
      lstm_(nn::JoinName(name, "lstm"), static_cast<int>(c.hidden()), static_cast<int>(c.hidden()),
            rng),
      bottleneck_(nn::JoinName(name, "bottleneck"), static_cast<int>(c.hidden()), kBottleneck, true,
                  rng),
      head_(nn::JoinName(name, "head"), kBottleneck, 2 * static_cast<int>(c.latent_dim()), true,
            rng) {}

nn::DiagGaussian SkillEncoder::Forward(nn::Tape& tape, const std::vector<nn::Var>& steps) {
  SPIRL_CHECK(!steps.empty(), "SkillEncoder needs at least one step");
  const int batch = steps.front().cols();
  nn::LstmState state = lstm_.ZeroState(tape, batch);
  // The input Linear folded into the LSTM's input path, applied to all H steps at once.
  nn::FoldedLstmInput folded =
      lstm_.FoldInput(tape, tape.Param(&input_.weight()), tape.Param(&input_.bias()));
  nn::Var gates = nn::Affine(folded.weight, nn::ConcatCols(steps), folded.bias);
  for (int t = 0; t < static_cast<int>(steps.size()); ++t) {
    state = lstm_.StepFromInputGates(tape, gates, t * batch, batch, state);
  }
  nn::Var out = head_.Forward(tape, bottleneck_.Forward(tape, state.h));
  return nn::DiagGaussian::FromMeanLogStd(out, bounds_);
}

void SkillEncoder::CollectParameters(nn::ParameterList* out) {
  input_.CollectParameters(out);
  lstm_.CollectParameters(out);
  bottleneck_.CollectParameters(out);
  head_.CollectParameters(out);
}

}  // namespace spirl::model
