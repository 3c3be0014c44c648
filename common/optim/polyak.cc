#include "common/optim/polyak.h"

#include "common/status.h"

namespace spirl::optim {

void PolyakUpdate(const nn::ParameterList& target, const nn::ParameterList& online, double tau) {
  SPIRL_CHECK(tau >= 0.0 && tau <= 1.0, "Polyak tau must lie in [0, 1]");
  SPIRL_CHECK(target.size() == online.size(), "Polyak parameter lists differ in length");
  const float keep = static_cast<float>(1.0 - tau), take = static_cast<float>(tau);
  for (size_t i = 0; i < target.size(); ++i) {
    nn::Matrix& t = target[i]->value;
    const nn::Matrix& o = online[i]->value;
    SPIRL_CHECK(t.rows() == o.rows() && t.cols() == o.cols(),
                "Polyak shape mismatch: " + target[i]->name + " vs " + online[i]->name);
    t = keep * t + take * o;
  }
}

}  // namespace spirl::optim
