#pragma once
// The run's prior at agent.prior_temperature: every load of a run's pretrained models (the
// learner's, an actor's, an evaluator's) sharpens the prior its method uses the same way, so
// the KL term, the prior-initialised policy, warm-up and `spirl evaluate --prior` all meet
// one prior.

#include "common/model/flat_prior_io.h"
#include "common/model/skill_model_io.h"
#include "proto/sac.pb.h"

namespace spirl::model {

// With agent.prior_temperature set, scales every Gaussian's std of the method's pretrained
// prior (the skill prior for SPIRL, the flat prior for FLAT_PRIOR and BC_SAC) by it, means and
// weights unchanged; otherwise, and for methods without one, changes nothing. `agent` must be
// validated. Either pointer may be null or hold no model when the method does not load it.
void ApplyPriorTemperature(const proto::SacAgentConfig& agent, LoadedSkillModel* skill,
                           LoadedFlatPrior* flat_prior);

}  // namespace spirl::model
