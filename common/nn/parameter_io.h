#pragma once
// Bridges nn parameters and optimiser state to the named-tensor format of common/io (one
// format for checkpoints and parameter snapshots).

#include <string>
#include <vector>

#include "common/io/tensor_io.h"
#include "common/nn/parameter.h"

namespace spirl::nn {

// The parameters' values by name (the Parameter owns the matrix; keep it alive).
std::vector<io::NamedTensor> ValuesAsNamedTensors(const ParameterList& params);

// Named matrices (e.g. optimiser state from Optimizer::State()) under a name prefix.
std::vector<io::NamedTensor> MatricesAsNamedTensors(
    const std::vector<std::pair<std::string, Matrix*>>& matrices, const std::string& prefix);

}  // namespace spirl::nn
