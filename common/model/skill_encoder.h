#pragma once
// SkillEncoder q(z | a_1..a_H) as in the SPiRL reference: Linear(in -> W), one LSTM cell of
// width W run over the H steps, then Linear(W -> 32) and Linear(32 -> 2 nz) on the last
// hidden state, giving the posterior's mean and (clamped) log-std. With a closed-loop
// decoder the per-step input is [a_t; s_t] instead of a_t.

#include <string>
#include <vector>

#include "common/nn/distributions/diag_gaussian.h"
#include "common/nn/linear.h"
#include "common/nn/lstm_cell.h"
#include "proto/skill_model.pb.h"

namespace spirl::model {

// The skill posterior network.
class SkillEncoder : public nn::Module {
 public:
  SkillEncoder(const std::string& name, const proto::SkillModelConfig& config, int input_dim,
               nn::Rng* rng);

  // steps: H inputs, each input_dim x batch.
  nn::DiagGaussian Forward(nn::Tape& tape, const std::vector<nn::Var>& steps);
  void CollectParameters(nn::ParameterList* out) override;

  int input_dim() const { return input_.in_features(); }

 private:
  nn::LogStdBounds bounds_;
  nn::Linear input_;
  nn::LstmCell lstm_;
  nn::Linear bottleneck_;
  nn::Linear head_;
};

}  // namespace spirl::model
