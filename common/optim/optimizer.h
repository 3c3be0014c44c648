#pragma once
// Optimizer: the interface of the gradient-descent optimisers. An optimiser updates the
// trainable parameters of an nn::ParameterList from their Parameter::grad; frozen parameters
// (trainable == false) are skipped and their state is left untouched. Its state is exposed as
// named matrices and named integer counters (common/io/counters.h) so that checkpoints can
// save it and a resumed run continues exactly.

#include <string>
#include <utility>
#include <vector>

#include "common/io/counters.h"
#include "common/nn/parameter.h"
#include "common/status.h"

namespace spirl::optim {

// One optimiser state matrix and its stable name ("<parameter name>/<slot>").
using NamedMatrix = std::pair<std::string, nn::Matrix*>;

// Base of every optimiser: holds the parameter list and the learning rate.
class Optimizer {
 public:
  virtual ~Optimizer() = default;
  Optimizer(const Optimizer&) = delete;
  Optimizer& operator=(const Optimizer&) = delete;

  // Applies one update to every trainable parameter from its current gradient.
  virtual void Step() = 0;
  // Every state matrix in a fixed order. The pointers stay valid for the optimiser's lifetime;
  // writing saved values into them (then ValidateState()) restores the optimiser exactly.
  virtual std::vector<NamedMatrix> State() = 0;
  // Every integer state (step counts, "<parameter name>/step") in a fixed order; the pointers
  // stay valid for the optimiser's lifetime, as State()'s.
  virtual std::vector<io::NamedCounter> Counters() = 0;
  // Checks the state after a load: shapes match the parameters, step counts are valid.
  virtual Status ValidateState() const = 0;

  // Zeroes the gradients of all parameters (frozen ones too).
  void ZeroGrad() { nn::ZeroGrads(params_); }
  const nn::ParameterList& params() const { return params_; }
  double lr() const { return lr_; }
  void set_lr(double lr) { lr_ = lr; }

 protected:
  Optimizer(nn::ParameterList params, double lr) : params_(std::move(params)), lr_(lr) {}

  nn::ParameterList params_;
  double lr_;
};

}  // namespace spirl::optim
