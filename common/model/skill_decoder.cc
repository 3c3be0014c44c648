#include "common/model/skill_decoder.h"

#include "common/status.h"

namespace spirl::model {

OpenLoopDecoder::OpenLoopDecoder(const std::string& name, const proto::SkillModelConfig& c,
                                 int action_dim, nn::Rng* rng)
    : horizon_(static_cast<int>(c.horizon())),
      input_(nn::JoinName(name, "input"), action_dim + static_cast<int>(c.latent_dim()),
             static_cast<int>(c.hidden()), true, rng),
      lstm_(nn::JoinName(name, "lstm"), static_cast<int>(c.hidden()), static_cast<int>(c.hidden()),
            rng),
      output_(nn::JoinName(name, "output"), static_cast<int>(c.hidden()), action_dim, true, rng) {}

std::vector<nn::Var> OpenLoopDecoder::Decode(nn::Tape& tape, const nn::Var& z,
                                             const std::vector<nn::Var>&) {
  const int batch = z.cols();
  nn::LstmState state = lstm_.ZeroState(tape, batch);
  nn::Var previous = tape.Constant(nn::Matrix::Zero(action_dim(), batch));
  std::vector<nn::Var> actions;
  actions.reserve(horizon_);
  // Linear([previous action, z]) folded into the LSTM's input path once per unroll.
  nn::FoldedLstmInput folded =
      lstm_.FoldInput(tape, tape.Param(&input_.weight()), tape.Param(&input_.bias()));
  for (int t = 0; t < horizon_; ++t) {
    nn::Var gates = nn::Affine(folded.weight, nn::ConcatRows({previous, z}), folded.bias);
    state = lstm_.StepFromInputGates(tape, gates, 0, batch, state);
    previous = output_.Forward(tape, state.h);
    actions.push_back(previous);
  }
  return actions;
}

void OpenLoopDecoder::CollectParameters(nn::ParameterList* out) {
  input_.CollectParameters(out);
  lstm_.CollectParameters(out);
  output_.CollectParameters(out);
}

ClosedLoopDecoder::ClosedLoopDecoder(const std::string& name, const proto::SkillModelConfig& c,
                                     int state_dim, int action_dim, nn::Rng* rng)
    : state_dim_(state_dim),
      mlp_(name,
           nn::MlpSpec{
               .input = state_dim + static_cast<int>(c.latent_dim()),
               .hidden = std::vector<int>(c.closed_loop_layers(), static_cast<int>(c.hidden())),
               .output = action_dim,
               .activation = nn::Activation::kLeakyRelu,
               .leaky_slope = 0.2f},
           rng) {}

nn::Var ClosedLoopDecoder::DecodeStep(nn::Tape& tape, const nn::Var& z, const nn::Var& s) {
  return mlp_.Forward(tape, nn::ConcatRows({s, z}), /*training=*/false);
}

std::vector<nn::Var> ClosedLoopDecoder::Decode(nn::Tape& tape, const nn::Var& z,
                                               const std::vector<nn::Var>& states) {
  SPIRL_CHECK(!states.empty(), "closed-loop decoding needs the observed states");
  // One MLP pass over all H steps: stack the steps as extra columns.
  const int batch = z.cols();
  std::vector<nn::Var> zs(states.size(), z);
  nn::Var all =
      mlp_.Forward(tape, nn::ConcatRows({nn::ConcatCols(states), nn::ConcatCols(zs)}), false);
  std::vector<nn::Var> actions;
  for (int t = 0; t < static_cast<int>(states.size()); ++t)
    actions.push_back(nn::SliceCols(all, t * batch, batch));
  return actions;
}

std::unique_ptr<SkillDecoder> MakeSkillDecoder(const std::string& name,
                                               const proto::SkillModelConfig& config, int state_dim,
                                               int action_dim, nn::Rng* rng) {
  if (config.decoder() == proto::SkillModelConfig::CLOSED_LOOP) {
    return std::make_unique<ClosedLoopDecoder>(name, config, state_dim, action_dim, rng);
  }
  return std::make_unique<OpenLoopDecoder>(name, config, action_dim, rng);
}

}  // namespace spirl::model
