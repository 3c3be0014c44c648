#pragma once
// Tensor conventions of the numerical core: float32, column-major Eigen matrices laid out
// features x batch (each column is one sample), so a linear layer is y = W x + b.

#include <Eigen/Core>

namespace spirl::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
using Vector = Eigen::Matrix<float, Eigen::Dynamic, 1>;
using RowVector = Eigen::Matrix<float, 1, Eigen::Dynamic>;

}  // namespace spirl::nn
