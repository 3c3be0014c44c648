#include "common/nn/parameter.h"

#include "common/status.h"

namespace spirl::nn {

void ZeroGrads(const ParameterList& params) {
  for (Parameter* p : params) p->ZeroGrad();
}

long NumValues(const ParameterList& params) {
  long n = 0;
  for (const Parameter* p : params) n += p->value.size();
  return n;
}

void CopyValues(const ParameterList& from, const ParameterList& to) {
  SPIRL_CHECK(from.size() == to.size(), "parameter lists differ in length");
  for (size_t i = 0; i < from.size(); ++i) {
    SPIRL_CHECK(from[i]->value.rows() == to[i]->value.rows() &&
                    from[i]->value.cols() == to[i]->value.cols(),
                "shape mismatch copying " + from[i]->name + " into " + to[i]->name);
    to[i]->value = from[i]->value;
  }
}

}  // namespace spirl::nn
