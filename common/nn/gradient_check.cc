#include "common/nn/gradient_check.h"

#include <cmath>
#include <sstream>

#include "common/nn/random.h"
#include "common/status.h"

namespace spirl::nn {
namespace {

double Project(const Matrix& out, const Matrix& weights) {
  double s = 0.0;
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    s += static_cast<double>(out.data()[i]) * static_cast<double>(weights.data()[i]);
  }
  return s;
}

// Compares one analytic entry with its numeric estimate, keeping the worst.
void Compare(double analytic, double numeric, const std::string& where,
             const GradientCheckOptions& options, GradientCheckResult* result) {
  const double err = std::abs(analytic - numeric);
  const double allowed =
      options.absolute_tolerance +
      options.relative_tolerance * std::max(std::abs(analytic), std::abs(numeric));
  if (err > result->max_abs_error) result->max_abs_error = err;
  if (err > allowed && result->ok) {
    result->ok = false;
    std::ostringstream os;
    os << where << ": analytic " << analytic << " numeric " << numeric;
    result->worst = os.str();
  }
}

}  // namespace

GradientCheckResult CheckGradients(const TapeProgram& program, const std::vector<Matrix>& inputs,
                                   const GradientCheckOptions& options) {
  GradientCheckResult result;
  Rng rng(12345);
  Matrix weights;
  std::vector<Matrix> analytic;
  {
    Tape tape;
    std::vector<Var> vars;
    for (const Matrix& m : inputs) vars.push_back(tape.Input(m));
    Var out = program(tape, vars);
    weights = rng.NormalMatrix(out.rows(), out.cols());
    tape.Backward(out, weights);
    for (const Var& v : vars) {
      analytic.push_back(v.grad().size() == 0 ? Matrix::Zero(v.rows(), v.cols()) : v.grad());
    }
  }
  auto evaluate = [&](const std::vector<Matrix>& xs) {
    Tape tape;
    std::vector<Var> vars;
    for (const Matrix& m : xs) vars.push_back(tape.Constant(m));
    return Project(program(tape, vars).value(), weights);
  };
  std::vector<Matrix> xs = inputs;
  for (size_t k = 0; k < xs.size(); ++k) {
    for (Eigen::Index i = 0; i < xs[k].size(); ++i) {
      const float original = xs[k].data()[i];
      xs[k].data()[i] = original + options.step;
      const double plus = evaluate(xs);
      xs[k].data()[i] = original - options.step;
      const double minus = evaluate(xs);
      xs[k].data()[i] = original;
      const double numeric = (plus - minus) / (2.0 * options.step);
      std::ostringstream where;
      where << "input " << k << " (" << i % xs[k].rows() << ", " << i / xs[k].rows() << ")";
      Compare(analytic[k].data()[i], numeric, where.str(), options, &result);
    }
  }
  return result;
}

GradientCheckResult CheckParameterGradients(const ParameterProgram& program,
                                            const ParameterList& params,
                                            const GradientCheckOptions& options) {
  GradientCheckResult result;
  Rng rng(54321);
  Matrix weights;
  ZeroGrads(params);
  {
    Tape tape;
    Var out = program(tape);
    weights = rng.NormalMatrix(out.rows(), out.cols());
    tape.Backward(out, weights);
  }
  std::vector<Matrix> analytic;
  for (const Parameter* p : params) analytic.push_back(p->grad);
  auto evaluate = [&] {
    Tape tape;
    return Project(program(tape).value(), weights);
  };
  for (size_t k = 0; k < params.size(); ++k) {
    Matrix& value = params[k]->value;
    for (Eigen::Index i = 0; i < value.size(); ++i) {
      const float original = value.data()[i];
      value.data()[i] = original + options.step;
      const double plus = evaluate();
      value.data()[i] = original - options.step;
      const double minus = evaluate();
      value.data()[i] = original;
      const double numeric = (plus - minus) / (2.0 * options.step);
      std::ostringstream where;
      where << params[k]->name << " (" << i % value.rows() << ", " << i / value.rows() << ")";
      Compare(analytic[k].data()[i], numeric, where.str(), options, &result);
    }
  }
  return result;
}

}  // namespace spirl::nn
