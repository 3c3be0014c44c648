#include "common/model/flat_prior_io.h"

#include "common/config/text_config.h"
#include "common/io/tensor_io.h"
#include "common/nn/parameter_io.h"

namespace spirl::model {

StatusOr<LoadedFlatPrior> LoadFlatPrior(const std::string& dir) {
  LoadedFlatPrior loaded;
  const std::string spec_path = dir + "/" + kFlatPriorSpecFile;
  const std::string weights_path = dir + "/" + kFlatPriorWeightsFile;
  SPIRL_ASSIGN_OR_RETURN(loaded.spec, config::LoadTextConfig<proto::SkillModelSpec>(spec_path));
  if (loaded.spec.prior_input_dim() == 0 || loaded.spec.model().latent_dim() == 0) {
    return InvalidArgumentError(spec_path + ": prior_input_dim and model.latent_dim must be set");
  }
  nn::Rng rng(0);
  loaded.net = std::make_unique<SkillPriorNet>(
      "prior", loaded.spec.model(), static_cast<int>(loaded.spec.prior_input_dim()), &rng);
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet set, io::LoadTensorSet(weights_path));
  SPIRL_RETURN_IF_ERROR(io::UnpackTensors(set, nn::ValuesAsNamedTensors(loaded.net->State()))
                            .WithContext(weights_path));
  return loaded;
}

}  // namespace spirl::model
