#pragma once
// RAII owners for MuJoCo objects. A compiled model is immutable after loading and may be
// shared read-only by any number of mjData (one per environment, possibly across threads).

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "common/status.h"

namespace spirl::envs {

using MjModelPtr = std::unique_ptr<mjModel, decltype(&mj_deleteModel)>;
using MjDataPtr = std::unique_ptr<mjData, decltype(&mj_deleteData)>;
using SharedMjModel = std::shared_ptr<const mjModel>;

// Compiles an MJCF document held in memory (through a MuJoCo virtual file system, no temp
// file). kInvalidArgument carries MuJoCo's message. Safe to call from several threads.
StatusOr<SharedMjModel> CompileMjcf(const std::string& xml);

// A fresh mjData for `model`; the model must outlive it (hold the SharedMjModel alongside).
MjDataPtr MakeMjData(const mjModel* model);

}  // namespace spirl::envs
