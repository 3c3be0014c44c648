#pragma once
// Saving and loading a trained skill model: weights (a TensorSet file, the project's one
// parameter format) plus a SkillModelSpec text file that says how to rebuild the model.

#include <memory>
#include <string>

#include "common/model/skill_model.h"
#include "common/status.h"
#include "proto/skill_model.pb.h"

namespace spirl::model {

inline constexpr char kSkillModelWeightsFile[] = "skill_model.spirlts";
inline constexpr char kSkillModelSpecFile[] = "skill_model.pbtxt";

SkillModelDims DimsOf(const proto::SkillModelSpec& spec);

// Writes <dir>/skill_model.spirlts and <dir>/skill_model.pbtxt, both atomically.
Status SaveSkillModel(const std::string& dir, const proto::SkillModelSpec& spec, SkillModel* model);

// A skill model rebuilt from a directory written by SaveSkillModel.
struct LoadedSkillModel {
  proto::SkillModelSpec spec;
  std::unique_ptr<SkillModel> model;
};
StatusOr<LoadedSkillModel> LoadSkillModel(const std::string& dir);

}  // namespace spirl::model
