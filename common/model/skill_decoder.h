#pragma once
// Skill decoders p(a_1..a_H | z): the reference's open-loop autoregressive LSTM (input
// [previous predicted action, z] -> Linear -> LSTM -> Linear(W -> action_dim), starting from
// zero input and state), and the closed-loop variant, an MLP over [s_t, z] run every step.

#include <memory>
#include <string>
#include <vector>

#include "common/nn/linear.h"
#include "common/nn/lstm_cell.h"
#include "common/nn/mlp.h"
#include "proto/skill_model.pb.h"

namespace spirl::model {

// Turns a latent skill into H actions.
class SkillDecoder : public nn::Module {
 public:
  // z: nz x batch. states: the H decoder states (state_dim x batch each) for a closed-loop
  // decoder; ignored (may be empty) for an open-loop one. Returns H action_dim x batch Vars.
  virtual std::vector<nn::Var> Decode(nn::Tape& tape, const nn::Var& z,
                                      const std::vector<nn::Var>& states) = 0;
  virtual bool closed_loop() const = 0;
  virtual int action_dim() const = 0;
  // Decoder-state dimension a closed-loop decoder reads (0 for open loop).
  virtual int state_dim() const = 0;
};

// Autoregressive LSTM decoder; its actions depend on z only.
class OpenLoopDecoder : public SkillDecoder {
 public:
  OpenLoopDecoder(const std::string& name, const proto::SkillModelConfig& config, int action_dim,
                  nn::Rng* rng);
  std::vector<nn::Var> Decode(nn::Tape& tape, const nn::Var& z,
                              const std::vector<nn::Var>& states) override;
  bool closed_loop() const override { return false; }
  int action_dim() const override { return output_.out_features(); }
  int state_dim() const override { return 0; }
  void CollectParameters(nn::ParameterList* out) override;

 private:
  int horizon_;
  nn::Linear input_;
  nn::LstmCell lstm_;
  nn::Linear output_;
};

// MLP decoder over [s_t; z]; run once per step with the state actually observed.
class ClosedLoopDecoder : public SkillDecoder {
 public:
  ClosedLoopDecoder(const std::string& name, const proto::SkillModelConfig& config, int state_dim,
                    int action_dim, nn::Rng* rng);
  std::vector<nn::Var> Decode(nn::Tape& tape, const nn::Var& z,
                              const std::vector<nn::Var>& states) override;
  // One step: the action for state s (state_dim x batch) under skill z.
  nn::Var DecodeStep(nn::Tape& tape, const nn::Var& z, const nn::Var& s);
  bool closed_loop() const override { return true; }
  int action_dim() const override { return mlp_.spec().output; }
  int state_dim() const override { return state_dim_; }
  void CollectParameters(nn::ParameterList* out) override { mlp_.CollectParameters(out); }

 private:
  int state_dim_;
  nn::Mlp mlp_;
};

// Builds the decoder the config asks for.
std::unique_ptr<SkillDecoder> MakeSkillDecoder(const std::string& name,
                                               const proto::SkillModelConfig& config, int state_dim,
                                               int action_dim, nn::Rng* rng);

}  // namespace spirl::model
