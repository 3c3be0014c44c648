#pragma once
// SacTrainer: `spirl train`, the synchronous in-process SPiRL loop and the oracle for the
// distributed service:
//   env -> agent.Act (skill z every H steps; decoder -> H actions) -> transition
//     -> TransitionRing -> one SacAgent::Update per transition (after warm-up)
// with periodic deterministic and stochastic evaluation episodes and a metrics CSV
// (env steps count low-level steps after warm-up, as in the paper; train_success_rate is
// the fraction of training episodes since the last row that reached the goal radius).
// Both the training and the evaluation episodes are played by envs::EpisodeRunner;
// evaluation episode e of round r is seeded envs::EvaluationSeed(r, e, mode).
// Domains with an episode score (envs::EpisodeScoreName: block stacking's "stacked_blocks",
// the episode's max_stacked_blocks) add two columns after those: <score> and
// <score>_stochastic, the mean over each mode's evaluation episodes.
//
// Checkpoints (checkpoint.spirlts, atomic) are taken every checkpoint_every env steps at
// episode boundaries, where the environment's next state is a pure function of the episode
// counter, and also at the budget and on a stop, wherever the episode is; they hold the agent
// (networks, targets, alpha, optimiser states), the counters (by name, exactly; see
// CheckpointCounters), the metrics window and, with checkpoint_replay, the replay contents.
// Checkpoints from before named counters (counters in the float tensor "trainer/counters")
// still load. All randomness is derived from counters
// (transition, update, episode, evaluation round), so a resume with the replay from a
// boundary checkpoint reproduces the uninterrupted run exactly; without the replay it
// refills it from scratch (warm-up); from a mid-episode one it abandons that episode.
// agent.spirlts holds the final agent for evaluation.

#include <atomic>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "common/io/counters.h"
#include "common/model/skill_executor.h"
#include "common/model/skill_model_io.h"
#include "envs/env.h"
#include "envs/episode_runner.h"
#include "learner/pretrain/flat_prior_trainer.h"
#include "learner/sac/agent_factory.h"
#include "learner/sac/q_health_monitor.h"
#include "learner/sac/sac_agent.h"
#include "proto/sac.pb.h"
#include "replay/table/transition_ring.h"

namespace spirl::train {

// Owns the environment(s), agent, replay and run directory of one training run.
class SacTrainer {
 public:
  // With `resume`, restores <run_dir>/checkpoint.spirlts; the config must equal the stored
  // one except for env_steps (to train longer).
  static StatusOr<std::unique_ptr<SacTrainer>> Create(proto::TrainConfig config,
                                                      bool resume = false);

  // Trains until config.env_steps; returns the last deterministic evaluation.
  StatusOr<envs::EpisodeSummary> Run(const std::atomic<bool>* stop = nullptr);
  // The eval_episodes episodes of evaluation round `round` in one mode, in the eval env.
  envs::EpisodeSummary Evaluate(bool deterministic, uint64_t round);

  const proto::TrainConfig& config() const { return config_; }
  int64_t env_steps() const { return env_steps_; }
  int64_t updates() const { return updates_; }
  learner::SacAgent& agent() { return *agent_; }
  // The counters a checkpoint stores now, by name (with the agent's optimiser step counts).
  std::map<std::string, int64_t> CounterValues();

 private:
  explicit SacTrainer(proto::TrainConfig config)
      : config_(std::move(config)), root_(config_.run().seed()) {}
  // Plays one high-level transition in the training env (acting with the policy, or with the
  // prior's samples when `with_prior`) and stores it; returns its steps and whether the
  // episode ended.
  std::pair<int, bool> CollectTransition(bool with_prior = false);
  void ResetTrainingEnv();
  std::string RunPath(const std::string& f) const { return config_.run().run_dir() + "/" + f; }
  Status SaveAgent(const std::string& path);
  Status SaveAgent() { return SaveAgent(RunPath("agent.spirlts")); }
  Status SaveCheckpoint();
  Status LoadCheckpoint();
  // The checkpoint's counters by name, pointing at this trainer's members and the agent's
  // optimisers; the replay's size and inserted count at the two given.
  std::vector<io::NamedCounter> CheckpointCounters(int64_t* replay_size, int64_t* replay_inserted);

  proto::TrainConfig config_;
  nn::Rng root_;
  learner::PretrainedModels models_;  // the skill model / flat prior the agent refers to
  std::unique_ptr<model::SkillExecutor> executor_;
  std::unique_ptr<envs::Env> env_, eval_env_;
  std::optional<envs::EpisodeRunner> runner_, eval_runner_;  // on env_ and eval_env_
  std::string score_name_;  // the domain's score column ("" = none)
  std::unique_ptr<learner::SacAgent> agent_;
  std::unique_ptr<replay::TransitionRing> replay_;
  // Counters; every random stream is derived from them.
  int64_t env_steps_ = 0;    // after warm-up
  int64_t total_steps_ = 0;  // including warm-up
  int64_t transitions_ = 0;
  int64_t updates_ = 0;
  int64_t episodes_ = 0;
  int64_t next_eval_ = 0;
  int64_t eval_round_ = 0;
  int64_t next_checkpoint_ = 0;
  int64_t checkpoint_steps_ = -1;  // env steps of the last checkpoint this process wrote
  bool at_episode_start_ = true;   // the training env was just reset (checkpoints are taken here)
  // Metrics accumulated since the last evaluation row.
  learner::SacMetrics window_;
  int64_t window_updates_ = 0;
  int64_t window_episodes_ = 0;       // training episodes that ended in the window
  int64_t window_successes_ = 0;      // ... and reached the goal radius
  learner::QHealthMonitor q_health_;  // Q's range and bounds over the window (not checkpointed)
};

}  // namespace spirl::train
