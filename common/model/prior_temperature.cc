#include "common/model/prior_temperature.h"

#include "common/config/train_config.h"

namespace spirl::model {

void ApplyPriorTemperature(const proto::SacAgentConfig& agent, LoadedSkillModel* skill,
                           LoadedFlatPrior* flat_prior) {
  if (!agent.has_prior_temperature() || !config::HasPretrainedPrior(agent.method())) return;
  const float shift = config::PriorLogStdShift(agent);
  if (config::UsesFlatPrior(agent.method())) {
    if (flat_prior != nullptr && flat_prior->net != nullptr) flat_prior->net->ShiftLogStd(shift);
  } else if (skill != nullptr && skill->model != nullptr) {
    skill->model->prior().ShiftLogStd(shift);
  }
}

}  // namespace spirl::model
