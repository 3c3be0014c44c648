#include "common/optim/moment_state.h"

#include <string>

namespace spirl::optim {
namespace {

constexpr int64_t kLowBits = 24;
constexpr int64_t kLowMask = (int64_t{1} << kLowBits) - 1;

bool SameShape(const nn::Matrix& a, const nn::Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols();
}

std::string ParamName(const nn::Parameter& p, size_t i) {
  return p.name.empty() ? "param" + std::to_string(i) : p.name;
}

}  // namespace

void EncodeStep(int64_t step, nn::Matrix* out) {
  SPIRL_CHECK(step >= 0 && step < (int64_t{1} << (2 * kLowBits)), "step count out of range");
  out->resize(1, 2);
  (*out)(0, 0) = static_cast<float>(step >> kLowBits);
  (*out)(0, 1) = static_cast<float>(step & kLowMask);
}

int64_t DecodeStep(const nn::Matrix& encoded) {
  if (encoded.rows() != 1 || encoded.cols() != 2) return -1;
  const float high = encoded(0, 0), low = encoded(0, 1);
  if (!(high >= 0.0f && low >= 0.0f && high <= static_cast<float>(kLowMask) &&
        low <= static_cast<float>(kLowMask))) {
    return -1;
  }
  const auto h = static_cast<int64_t>(high), l = static_cast<int64_t>(low);
  if (static_cast<float>(h) != high || static_cast<float>(l) != low) return -1;  // not integral
  return (h << kLowBits) | l;
}

MomentState::MomentState(const nn::ParameterList& params) {
  slots_.reserve(params.size());
  for (const nn::Parameter* p : params) {
    SPIRL_CHECK(p != nullptr, "null parameter in optimiser list");
    Slots s;
    EncodeStep(0, &s.step);
    s.exp_avg = nn::Matrix::Zero(p->value.rows(), p->value.cols());
    s.exp_avg_sq = nn::Matrix::Zero(p->value.rows(), p->value.cols());
    slots_.push_back(std::move(s));
  }
}

int64_t MomentState::IncrementStep(size_t i) {
  const int64_t next = step(i) + 1;
  SPIRL_CHECK(next > 0, "corrupt optimiser step count");
  EncodeStep(next, &slots_[i].step);
  return next;
}

std::vector<NamedMatrix> MomentState::Named(const nn::ParameterList& params) {
  std::vector<NamedMatrix> named;
  named.reserve(3 * slots_.size());
  for (size_t i = 0; i < slots_.size(); ++i) {
    const std::string name = ParamName(*params[i], i);
    named.emplace_back(name + "/step", &slots_[i].step);
    named.emplace_back(name + "/exp_avg", &slots_[i].exp_avg);
    named.emplace_back(name + "/exp_avg_sq", &slots_[i].exp_avg_sq);
  }
  return named;
}

Status MomentState::Validate(const nn::ParameterList& params) const {
  if (params.size() != slots_.size()) {
    return InternalError("optimiser state for " + std::to_string(slots_.size()) +
                         " parameters, list has " + std::to_string(params.size()));
  }
  for (size_t i = 0; i < slots_.size(); ++i) {
    const std::string name = ParamName(*params[i], i);
    if (DecodeStep(slots_[i].step) < 0) {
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

}  // namespace spirl::optim
