#include "common/model/skill_model_io.h"

#include "common/config/text_config.h"
#include "common/io/tensor_io.h"
#include "common/nn/parameter_io.h"

namespace spirl::model {

SkillModelDims DimsOf(const proto::SkillModelSpec& spec) {
  return SkillModelDims{.action_dim = static_cast<int>(spec.action_dim()),
                        .prior_input_dim = static_cast<int>(spec.prior_input_dim()),
                        .decoder_state_dim = static_cast<int>(spec.decoder_state_dim())};
}

Status SaveSkillModel(const std::string& dir, const proto::SkillModelSpec& spec,
                      SkillModel* model) {
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(nn::ValuesAsNamedTensors(model->State()), &set));
  set.set_model("skill_model");
  set.set_version(spec.steps());
  SPIRL_RETURN_IF_ERROR(io::SaveTensorSet(dir + "/" + kSkillModelWeightsFile, set));
  return config::SaveTextConfig(dir + "/" + kSkillModelSpecFile, spec);
}

StatusOr<LoadedSkillModel> LoadSkillModel(const std::string& dir) {
  LoadedSkillModel loaded;
  SPIRL_ASSIGN_OR_RETURN(
      loaded.spec, config::LoadTextConfig<proto::SkillModelSpec>(dir + "/" + kSkillModelSpecFile));
  const SkillModelDims dims = DimsOf(loaded.spec);
  if (dims.action_dim <= 0 || dims.prior_input_dim <= 0) {
    return InvalidArgumentError(dir + "/" + kSkillModelSpecFile +
                                ": action_dim and prior_input_dim must be positive");
  }
  nn::Rng rng(0);
  loaded.model = std::make_unique<SkillModel>(loaded.spec.model(), dims, &rng);
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet set,
                         io::LoadTensorSet(dir + "/" + kSkillModelWeightsFile));
  SPIRL_RETURN_IF_ERROR(io::UnpackTensors(set, nn::ValuesAsNamedTensors(loaded.model->State()))
                            .WithContext(dir + "/" + kSkillModelWeightsFile));
  return loaded;
}

}  // namespace spirl::model
