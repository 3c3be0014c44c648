#pragma once
// A trained policy of a `spirl train` run directory, replayed on the run's own task: what
// `spirl render-blocks --run` and `spirl render-kitchen --run` draw. Loads
// <run>/config.pbtxt (relative model paths that exist under the run directory are taken
// from there: exported runs, train/policy_export.h), builds the task through env_factory and
// the policy (and, for skill methods, the frozen decoder) as an actor does, then fills the policy's
// tensors from the agent file (agent.spirlts or a checkpoint, which also hold critics and optimiser
// state). LoadPrior instead acts with the run's frozen prior alone: the diagnostic of a prior
// before any RL (`spirl evaluate --prior`). Episodes are played by envs::EpisodeRunner, as in
// training and evaluation. Threading: not thread-safe; one owner thread.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/io/tensor_io.h"
#include "common/model/actor_models.h"
#include "common/model/skill_executor.h"
#include "common/status.h"
#include "envs/env.h"
#include "envs/episode_runner.h"
#include "proto/sac.pb.h"

namespace spirl::train {

// The tensors of `agent` (an agent file or checkpoint) that are `policy`'s, by its names, in
// the file's order: what TrainedPolicy loads and `spirl export` keeps.
proto::TensorSet PolicyTensorsOf(const proto::TensorSet& agent, model::PolicyNet& policy);

// The run's task, models and policy, ready to act.
class TrainedPolicy {
 public:
  // `run_dir` is a `spirl train` run (its config.pbtxt) or a `spirl run` service run (the
  // train section of its service_config.pbtxt; the learner's agent.spirlts).
  // kInvalidArgument: no or a bad config in `run_dir`; kNotFound / kDataLoss: the
  // agent file (default <run_dir>/agent.spirlts) is missing or corrupt; kInvalidArgument:
  // it lacks one of the policy's tensors or has another shape. Errors name the path.
  static StatusOr<std::unique_ptr<TrainedPolicy>> Load(const std::string& run_dir,
                                                       const std::string& agent_path = "");
  // The run's task acted on by its prior instead of an agent: u = the prior's mode
  // (deterministic: a Gaussian's mean, a mixture's heaviest component's mean) or a sample of it,
  // executed as the policy would be, scale * tanh(u). The prior is the skill prior p(z | s)
  // (SPIRL), N(0, I) (SSP_NO_PRIOR: random skills) or the flat prior p(a | s) (FLAT_PRIOR,
  // BC_SAC). For a Gaussian prior this is the prior-initialised policy before any update.
  // `run` is a run directory or a TrainConfig or ServiceConfig file (model paths as
  // `spirl train` reads them);
  // no agent file is read. kInvalidArgument for FLAT_SAC, which has no prior.
  static StatusOr<std::unique_ptr<TrainedPolicy>> LoadPrior(const std::string& run);

  const proto::TrainConfig& config() const { return config_; }
  envs::Env& env() { return *env_; }

  // One episode from Reset(seed): the policy's mean (or samples with `stochastic`), each
  // skill decoded for its horizon; the policy's stream is Rng(seed). `observer` sees every
  // observation, the env in its state (e.g. to copy the simulator's joint positions).
  envs::EpisodeResult Play(uint64_t seed, bool stochastic,
                           const envs::EpisodeObserver& observer = {});
  // The spread of stochastic Play's samples about their (component's) mean, as a factor
  // (PolicyNet::Act): 1 (default) plays the policy as trained. Must be >= 0.
  void set_temperature(float temperature) { temperature_ = temperature; }

 private:
  TrainedPolicy() = default;
  // Config, task, models and episode runner of `config_path`, a TrainConfig or a
  // ServiceConfig (its train section), model paths relative to the run directory `run_dir`
  // where they exist there ("" = as written).
  static StatusOr<std::unique_ptr<TrainedPolicy>> LoadTask(const std::string& config_path,
                                                           const std::string& run_dir);

  proto::TrainConfig config_;
  std::unique_ptr<envs::Env> env_;
  model::ActorModels models_;
  std::optional<model::SkillExecutor> executor_;
  std::optional<envs::EpisodeRunner> runner_;  // on env_ with executor_
  bool act_with_prior_ = false;
  model::SkillPriorNet* prior_ = nullptr;  // LoadPrior; nullptr = N(0, I)
  float temperature_ = 1.0f;
};

}  // namespace spirl::train
