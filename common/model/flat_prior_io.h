#pragma once
// Loading a flat action prior p(a | s) written by `spirl pretrain --flat`: weights (a
// TensorSet file) plus a SkillModelSpec whose model has latent_dim = action_dim, horizon 1.

#include <memory>
#include <string>

#include "common/model/skill_prior_net.h"
#include "common/status.h"
#include "proto/skill_model.pb.h"

namespace spirl::model {

inline constexpr char kFlatPriorWeightsFile[] = "flat_prior.spirlts";
inline constexpr char kFlatPriorSpecFile[] = "flat_prior.pbtxt";

// A flat prior rebuilt from a flat-mode run directory.
struct LoadedFlatPrior {
  proto::SkillModelSpec spec;  // model.latent_dim = action_dim, horizon 1
  std::unique_ptr<SkillPriorNet> net;
};
// Errors: the spec or weights file is missing or malformed, or they do not match.
StatusOr<LoadedFlatPrior> LoadFlatPrior(const std::string& dir);

}  // namespace spirl::model
