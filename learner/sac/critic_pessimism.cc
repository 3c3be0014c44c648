#include "learner/sac/critic_pessimism.h"

#include "common/status.h"

namespace spirl::learner {

PessimisticQ CombineCritics(const nn::Matrix& q0, const nn::Matrix& q1, float pessimism) {
  SPIRL_CHECK(q0.rows() == q1.rows() && q0.cols() == q1.cols(),
              "CombineCritics: the critics' values differ in shape");
  // mask = 1 where Q0 is the smaller (ties go to Q0), as nn::Min.
  const nn::Matrix mask = (q0.array() <= q1.array()).cast<float>().matrix();
  PessimisticQ out;
  if (pessimism == 1.0f) {
    out.value = mask.cwiseProduct(q0) + (1.0f - mask.array()).matrix().cwiseProduct(q1);
    out.weights = {mask, (1.0f - mask.array()).matrix()};
    return out;
  }
  const float smaller = 0.5f * (1.0f + pessimism), larger = 0.5f * (1.0f - pessimism);
  out.weights = {(mask.array() * smaller + (1.0f - mask.array()) * larger).matrix(),
                 (mask.array() * larger + (1.0f - mask.array()) * smaller).matrix()};
  out.value = out.weights[0].cwiseProduct(q0) + out.weights[1].cwiseProduct(q1);
  return out;
}

PessimisticQ CombineCritics(std::span<const nn::Matrix> q, float pessimism) {
  SPIRL_CHECK(q.size() >= 2, "CombineCritics: needs at least two critics");
  if (q.size() == 2) return CombineCritics(q[0], q[1], pessimism);
  for (const nn::Matrix& qi : q) {
    SPIRL_CHECK(qi.rows() == q[0].rows() && qi.cols() == q[0].cols(),
                "CombineCritics: the critics' values differ in shape");
  }
  const float n = static_cast<float>(q.size());
  nn::Matrix mean = q[0];
  for (size_t i = 1; i < q.size(); ++i) mean += q[i];
  mean /= n;
  nn::Matrix variance = nn::Matrix::Zero(mean.rows(), mean.cols());
  for (const nn::Matrix& qi : q) variance.array() += (qi - mean).array().square();
  const nn::Matrix sd = (variance.array() / n).sqrt().matrix();
  PessimisticQ out;
  out.value = mean - pessimism * sd;
  // d sd / d Q_i = (Q_i - mean) / (N sd); where sd = 0 the critics agree and only the mean moves.
  const nn::Matrix scale = (sd.array() > 0.0f).select(pessimism / (n * sd.array()), 0.0f).matrix();
  out.weights.reserve(q.size());
  for (const nn::Matrix& qi : q) {
    out.weights.push_back((1.0f / n - (qi - mean).array() * scale.array()).matrix());
  }
  return out;
}

}  // namespace spirl::learner
