#pragma once
// Loading a learner ParameterSnapshot into the actor's PolicyNet: the snapshot's TensorSet
// carries PolicyNet::State() by name; loading is all or nothing, so a bad snapshot leaves
// the previous parameters in place.
// Threading: call on the thread that owns the PolicyNet.

#include "common/model/policy_net.h"
#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::actor {

// Copies every tensor of the snapshot into `policy`. InvalidArgument naming the version and
// the tensor when one is missing, unexpected, duplicated, of another shape, or not finite
// (nothing is changed then).
Status LoadPolicySnapshot(const proto::ParameterSnapshot& snapshot, model::PolicyNet* policy);

// The policy's State() as a TensorSet (what the learner publishes; tests and tools use it).
StatusOr<proto::TensorSet> PolicyTensors(model::PolicyNet* policy);

}  // namespace spirl::actor
