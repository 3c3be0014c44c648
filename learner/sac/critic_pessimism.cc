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
    out.weight0 = mask;
    out.weight1 = (1.0f - mask.array()).matrix();
    return out;
  }
  const float smaller = 0.5f * (1.0f + pessimism), larger = 0.5f * (1.0f - pessimism);
  out.weight0 = (mask.array() * smaller + (1.0f - mask.array()) * larger).matrix();
  out.weight1 = (mask.array() * larger + (1.0f - mask.array()) * smaller).matrix();
  out.value = out.weight0.cwiseProduct(q0) + out.weight1.cwiseProduct(q1);
  return out;
}

}  // namespace spirl::learner
