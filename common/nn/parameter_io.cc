#include "common/nn/parameter_io.h"

#include "common/nn/module.h"

namespace spirl::nn {

std::vector<io::NamedTensor> ValuesAsNamedTensors(const ParameterList& params) {
  std::vector<io::NamedTensor> out;
  out.reserve(params.size());
  for (Parameter* p : params) out.push_back({p->name, &p->value});
  return out;
}

std::vector<io::NamedTensor> MatricesAsNamedTensors(
    const std::vector<std::pair<std::string, Matrix*>>& matrices, const std::string& prefix) {
  std::vector<io::NamedTensor> out;
  out.reserve(matrices.size());
  for (const auto& [name, m] : matrices) out.push_back({JoinName(prefix, name), m});
  return out;
}

}  // namespace spirl::nn
