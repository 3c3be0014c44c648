#include "common/optim/moment_state.h"

#include <cmath>
#include <string>

namespace spirl::optim {
namespace {

bool SameShape(const nn::Matrix& a, const nn::Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols();
}

std::string ParamName(const nn::Parameter& p, size_t i) {
  return p.name.empty() ? "param" + std::to_string(i) : p.name;
}

}  // namespace

MomentState::MomentState(const nn::ParameterList& params) {
  slots_.reserve(params.size());
  for (const nn::Parameter* p : params) {
    SPIRL_CHECK(p != nullptr, "null parameter in optimiser list");
    Slots s;
    s.exp_avg = nn::Matrix::Zero(p->value.rows(), p->value.cols());
    s.exp_avg_sq = nn::Matrix::Zero(p->value.rows(), p->value.cols());
    slots_.push_back(std::move(s));
  }
}

int64_t MomentState::IncrementStep(size_t i) {
  SPIRL_CHECK(slots_[i].step >= 0, "corrupt optimiser step count");
  return ++slots_[i].step;
}

std::vector<NamedMatrix> MomentState::Named(const nn::ParameterList& params) {
  std::vector<NamedMatrix> named;
  named.reserve(2 * slots_.size());
  for (size_t i = 0; i < slots_.size(); ++i) {
    const std::string name = ParamName(*params[i], i);
    named.emplace_back(name + "/exp_avg", &slots_[i].exp_avg);
    named.emplace_back(name + "/exp_avg_sq", &slots_[i].exp_avg_sq);
  }
  return named;
}

std::vector<io::NamedCounter> MomentState::Counters(const nn::ParameterList& params) {
  std::vector<io::NamedCounter> counters;
  counters.reserve(slots_.size());
  for (size_t i = 0; i < slots_.size(); ++i) {
    counters.push_back({ParamName(*params[i], i) + "/step", &slots_[i].step});
  }
  return counters;
}

Status MomentState::Validate(const nn::ParameterList& params) const {
  if (params.size() != slots_.size()) {
    return InternalError("optimiser state for " + std::to_string(slots_.size()) +
                         " parameters, list has " + std::to_string(params.size()));
  }
  for (size_t i = 0; i < slots_.size(); ++i) {
    const std::string name = ParamName(*params[i], i);
    if (slots_[i].step < 0) {
      return InvalidArgumentError(name + "/step is not a valid step count");
    }
    if (!SameShape(slots_[i].exp_avg, params[i]->value) ||
        !SameShape(slots_[i].exp_avg_sq, params[i]->value)) {
      return InvalidArgumentError(name + ": optimiser moments do not match the parameter shape " +
                                  std::to_string(params[i]->value.rows()) + "x" +
                                  std::to_string(params[i]->value.cols()));
    }
  }
  return OkStatus();
}

MomentOptimizer::MomentOptimizer(nn::ParameterList params, const MomentOptions& options,
                                 const char* name)
    : Optimizer(std::move(params), options.lr), moments_(options), name_(name), state_(params_) {
  SPIRL_CHECK(options.lr >= 0.0 && options.eps >= 0.0 && options.weight_decay >= 0.0,
              std::string(name) + " needs lr, eps, weight_decay >= 0");
  SPIRL_CHECK(
      options.beta1 >= 0.0 && options.beta1 < 1.0 && options.beta2 >= 0.0 && options.beta2 < 1.0,
      std::string(name) + " betas must lie in [0, 1)");
}

void MomentOptimizer::Step() {
  const float beta2 = static_cast<float>(moments_.beta2);
  const float one_minus_beta1 = static_cast<float>(1.0 - moments_.beta1);
  const float one_minus_beta2 = static_cast<float>(1.0 - moments_.beta2);
  const float weight_decay = static_cast<float>(moments_.weight_decay);
  for (size_t i = 0; i < params_.size(); ++i) {
    nn::Parameter& p = *params_[i];
    if (!p.trainable) continue;
    SPIRL_CHECK(p.grad.rows() == p.value.rows() && p.grad.cols() == p.value.cols(),
                std::string(name_) + ": " + p.name +
                    " has no gradient of its shape (ZeroGrad before Backward)");
    MomentState::Slots& s = state_.slots(i);
    const int64_t t = state_.IncrementStep(i);
    auto m = s.exp_avg.array();
    auto v = s.exp_avg_sq.array();
    auto update_moments = [&](const auto& g) {
      m += one_minus_beta1 * (g - m);  // exp_avg.lerp_(grad, 1 - beta1)
      v = beta2 * v + one_minus_beta2 * g.square();
    };
    if (weight_decay != 0.0f && !moments_.decoupled_weight_decay) {
      update_moments((p.grad.array() + weight_decay * p.value.array()).eval());
    } else {
      if (weight_decay != 0.0f) {
        p.value *= static_cast<float>(1.0 - lr_ * moments_.weight_decay);
      }
      update_moments(p.grad.array());
    }
    const MomentStep step{
        .t = t,
        .bias_correction1 = 1.0 - std::pow(moments_.beta1, static_cast<double>(t)),
        .bias_correction2 = 1.0 - std::pow(moments_.beta2, static_cast<double>(t))};
    Apply(p, s.exp_avg, s.exp_avg_sq, step);
  }
}

}  // namespace spirl::optim
