#include "actor/service/policy_snapshot.h"

#include "common/io/tensor_io.h"
#include "common/nn/parameter_io.h"

namespace spirl::actor {

Status LoadPolicySnapshot(const proto::ParameterSnapshot& snapshot, model::PolicyNet* policy) {
  return io::UnpackTensors(snapshot.policy(), nn::ValuesAsNamedTensors(policy->State()))
      .WithContext("parameter snapshot version " + std::to_string(snapshot.version()));
}

StatusOr<proto::TensorSet> PolicyTensors(model::PolicyNet* policy) {
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(nn::ValuesAsNamedTensors(policy->State()), &set));
  set.set_model("policy");
  return set;
}

}  // namespace spirl::actor
