#pragma once
// Defaults and validation of the downstream-RL configs (proto/sac.proto).

#include <span>
#include <string>
#include <vector>

#include "common/config/config_errors.h"
#include "common/status.h"
#include "proto/sac.pb.h"

namespace spirl::config {

// Fills the reference defaults for the chosen method and records bad fields.
void ResolveSacAgentConfig(proto::SacAgentConfig* config, ConfigErrors errors);

// The whole `spirl train` config. The maze defaults apply only to the maze domain; a
// block-stacking config's `block_stack` is checked where the environment is made
// (actor::MakeEnv), since common cannot depend on actor.
Status ValidateTrainConfig(proto::TrainConfig* config);

// Domain names of TrainConfig.domain, equal to the dataset headers' domains.
inline constexpr char kMazeDomain[] = "maze";
inline constexpr char kBlockStackDomain[] = "block_stack";
inline constexpr char kKitchenDomain[] = "kitchen";

// The downstream task's domain: config.domain(), or "block_stack" when `block_stack` is
// set, "kitchen" when `kitchen` is set, else "maze". kInvalidArgument naming the field for
// an unknown domain or for a config that sets another domain's environment message (`env`
// with block_stack, `block_stack` with maze, `kitchen` with either, ...). Needs no
// validation first; does not modify the config.
StatusOr<std::string> TrainDomain(const proto::TrainConfig& config);

bool IsSkillMethod(proto::SacMethod method);  // acts in skill space (needs a skill model)
bool UsesFlatPrior(proto::SacMethod method);  // needs a flat-mode pretrained p(a|s)
bool IsSkillMethodWithoutPrior(proto::SacMethod method);  // SSP_NO_PRIOR, SSP_ENTROPY
bool IsEntropyMethod(proto::SacMethod method);  // D = log pi, not a KL: SAC, BC_SAC, SSP_ENTROPY
bool IsKlSkillMethod(proto::SacMethod method);  // skill space with a KL: SPIRL, SSP_NO_PRIOR
bool IsKlOnlySkillSquash(proto::SkillSquash squash);  // the squashes only a KL skill method may use
// SKILL_SQUASH_BOX's box: at least one dimension, as many lower as upper ends, each interval
// finite with low < high; each mistake is recorded under "skill_low".
void CheckSkillBox(std::span<const float> low, std::span<const float> high,
                   const ConfigErrors& errors);
// The methods a predicate holds for, in the enum's order, e.g. "SPIRL, SSP_NO_PRIOR" for
// IsKlSkillMethod: error messages name them from the predicate, so the two cannot drift apart.
std::string MethodNames(bool (*holds)(proto::SacMethod));
bool IsKlMethod(proto::SacMethod method);  // D is a KL (to a prior or N(0, I)): !IsEntropyMethod
bool HasPriorShapedPolicy(proto::SacMethod method);  // policy = prior architecture (BatchNorm MLP)
// SPIRL, FLAT_PRIOR, BC_SAC: the methods that load a pretrained prior (the skill prior or the
// flat p(a|s)) and initialise their policy from it.
bool HasPretrainedPrior(proto::SacMethod method);
// log(agent.prior_temperature), 0 when unset: what the run adds to its pretrained prior's
// log-stds.
float PriorLogStdShift(const proto::SacAgentConfig& agent);
// log(agent.policy_init_temperature), 0 when unset: what a prior-initialised policy adds to
// its prior's log-stds.
float PolicyInitLogStdShift(const proto::SacAgentConfig& agent);
// KL(pi || p) in nats of a prior-initialised policy at its start, policy_init_temperature T
// over latent_dim dimensions: latent_dim (T^2 / 2 - log T - 1/2), the closed form for a
// Gaussian whose std is T times its prior's at the same mean (and, nearly, for a mixture copy
// of a mixture prior whose components do not overlap); 0 when T is unset. With
// policy_spread_from_prior the policy keeps that spread, so it is a floor under the KL that a
// target_divergence at or below it cannot reach.
double PolicyInitKl(const proto::SacAgentConfig& agent, int latent_dim);

// Sets agent.method to `method` (a command line's --method over a config file's method).
// When the switch crosses between the KL methods and the entropy methods, the settings that
// belong to the old family are cleared, since they mean something else (or nothing) in the
// new one: target_divergence (a KL target vs a target of log pi) and, for an entropy method,
// kl_estimate. Returns one line per cleared setting, for the log.
std::vector<std::string> SwitchMethod(proto::TrainConfig* config, proto::SacMethod method);

}  // namespace spirl::config
