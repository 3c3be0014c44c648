#pragma once
// The shared part of the Adam-family optimisers (Adam, RAdam), as in torch.optim:
// MomentState, the per-parameter state (a step count, the first moment exp_avg and the
// second moment exp_avg_sq, each parameter-shaped), and MomentOptimizer, the base that checks
// the hyperparameters and runs the common step (gradient check, step count, weight decay,
// moment updates, bias corrections) before the subclass's update rule. Step counts are
// integer counters (common/io/counters.h), the moments named matrices.

#include <cstdint>
#include <vector>

#include "common/io/counters.h"
#include "common/nn/parameter.h"
#include "common/optim/optimizer.h"
#include "common/status.h"

namespace spirl::optim {

// Moments and step counts for a list of parameters, created zero (as torch's lazy init).
class MomentState {
 public:
  // The state of one parameter.
  struct Slots {
    int64_t step = 0;       // updates applied so far
    nn::Matrix exp_avg;     // parameter-shaped
    nn::Matrix exp_avg_sq;  // parameter-shaped
  };

  explicit MomentState(const nn::ParameterList& params);

  Slots& slots(size_t i) { return slots_[i]; }
  const Slots& slots(size_t i) const { return slots_[i]; }
  int64_t step(size_t i) const { return slots_[i].step; }
  // Increments parameter i's step count and returns the new value.
  int64_t IncrementStep(size_t i);

  // Names "<param>/exp_avg", "<param>/exp_avg_sq" per parameter, in order (a parameter
  // without a name is called "param<i>").
  std::vector<NamedMatrix> Named(const nn::ParameterList& params);
  // Names "<param>/step" per parameter, in order.
  std::vector<io::NamedCounter> Counters(const nn::ParameterList& params);
  // InvalidArgument naming the parameter for a negative step count or moments of another shape.
  Status Validate(const nn::ParameterList& params) const;

 private:
  std::vector<Slots> slots_;
};

// Hyperparameters common to the Adam family.
struct MomentOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
  // false: L2 (grad += weight_decay * param); true: param *= 1 - lr * weight_decay.
  bool decoupled_weight_decay = false;
};

// Base of the Adam-family optimisers: the state, and a Step() that per trainable parameter
// checks the gradient's shape, counts the step, applies weight decay, updates the moments
// (exp_avg.lerp_(grad, 1 - beta1), exp_avg_sq = beta2 exp_avg_sq + (1 - beta2) grad^2) and
// hands the bias corrections to the subclass's Apply.
class MomentOptimizer : public Optimizer {
 public:
  void Step() final;
  std::vector<NamedMatrix> State() override { return state_.Named(params_); }
  std::vector<io::NamedCounter> Counters() override { return state_.Counters(params_); }
  Status ValidateState() const override { return state_.Validate(params_); }

  // Updates applied so far to parameter i.
  int64_t step_count(size_t i) const { return state_.step(i); }

 protected:
  // One parameter's step as Apply sees it: the moments already updated.
  struct MomentStep {
    int64_t t = 0;                // this update's number (1 for the first)
    double bias_correction1 = 0;  // 1 - beta1^t
    double bias_correction2 = 0;  // 1 - beta2^t
  };

  // Aborts (naming the optimiser `name`) unless lr, eps, weight_decay >= 0 and the betas lie
  // in [0, 1).
  MomentOptimizer(nn::ParameterList params, const MomentOptions& options, const char* name);

  // The optimiser's update rule: moves p.value given the updated moments.
  virtual void Apply(nn::Parameter& p, const nn::Matrix& exp_avg, const nn::Matrix& exp_avg_sq,
                     const MomentStep& step) = 0;

 private:
  MomentOptions moments_;
  const char* name_;
  MomentState state_;
};

}  // namespace spirl::optim
