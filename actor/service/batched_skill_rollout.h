#pragma once
// BatchedSkillRollout: N environments stepped together under one policy and one decoder.
//   envs needing a new action -> ONE PolicyNet::Act over their observations (obs_dim x k)
//     -> open-loop decoder: ONE Decode of their z (nz x k) into H actions each
//        closed-loop decoder: ONE DecodeStep over all N envs every low-level step
//        flat method: the policy's action is the env action (H = 1)
//     -> EnvBatch::Step -> finished skills become high-level transitions
// A transition is exactly SacTrainer::CollectTransition's: start observation, executed
// action (z, or the flat action), reward = sum of the low-level rewards, the observation
// after the last step, done = 1 when the episode ended (time limit or goal), the low-level
// steps taken and the policy version that chose the action. An episode that ends mid-skill
// ends the skill; that environment is reset at once and picks a new skill next step, so
// environments may drift out of phase.
// Seeding: env i's episode e starts from EpisodeSeed(seed, stream, i, e); decision round r
// (one policy call) samples from Rng(seed).Fork("act").Fork(stream).Fork(r).
// Threading: not thread-safe; the policy and skill model must not be used elsewhere
// concurrently.

#include <cstdint>
#include <memory>
#include <vector>

#include "actor/service/transition_block.h"
#include "common/model/policy_net.h"
#include "common/model/skill_model.h"
#include "common/obs/obs_spec.h"
#include "common/status.h"
#include "envs/env_batch.h"
#include "proto/maze.pb.h"
#include "proto/sac.pb.h"

namespace spirl::actor {

struct RolloutOptions {
  uint64_t seed = 0;           // the run seed
  uint64_t stream = 0;         // this actor's index (distinct actors, distinct streams)
  bool deterministic = false;  // act with the policy mean (evaluation); training samples
};

class BatchedSkillRollout {
 public:
  // `envs` must not auto-reset. `skill` is the frozen skill model for skill methods, nullptr
  // for flat ones. Errors: InvalidArgument when the policy's action size does not match the
  // skill latent (or the env action for flat methods) or the decoder's inputs do not match
  // the observation spec.
  static StatusOr<std::unique_ptr<BatchedSkillRollout>> Create(std::unique_ptr<envs::EnvBatch> envs,
                                                               model::PolicyNet* policy,
                                                               model::SkillModel* skill,
                                                               RolloutOptions options);
  // `train`'s task (either domain, actor::MakeEnvBatch), n copies sharing one compiled
  // model, without auto-reset.
  static StatusOr<std::unique_ptr<envs::EnvBatch>> MakeEnvs(const proto::TrainConfig& train, int n);
  // The maze task `config`, the same way.
  static StatusOr<std::unique_ptr<envs::EnvBatch>> MakeEnvs(const proto::MazeEnvConfig& config,
                                                            int n);

  static uint64_t EpisodeSeed(uint64_t seed, uint64_t stream, int env, uint64_t episode);

  // Advances every environment by one low-level step; transitions whose skill finished are
  // appended to `out` (in environment order), labelled with `policy_version`.
  void Step(uint64_t policy_version, TransitionBlock* out);

  int num_envs() const { return envs_->size(); }
  int horizon() const { return horizon_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }  // executed high-level action (z or flat)
  int64_t env_steps() const { return env_steps_; }
  int64_t transitions() const { return transitions_; }
  int64_t episodes() const { return episodes_; }
  int64_t successes() const { return successes_; }
  envs::EnvBatch& envs() { return *envs_; }

 private:
  BatchedSkillRollout() = default;
  void ChooseActions();
  void FillLowLevelActions();

  std::unique_ptr<envs::EnvBatch> envs_;
  model::PolicyNet* policy_ = nullptr;
  model::SkillModel* skill_ = nullptr;
  bool closed_loop_ = false;
  RolloutOptions options_;
  nn::Rng act_root_;
  int horizon_ = 1, obs_dim_ = 0, action_dim_ = 0, env_action_dim_ = 0;
  ObsSelector decoder_select_;
  // Per environment (columns): the skill's start observation, executed action, decoded
  // plan (open loop: H * env_action_dim rows), step within the skill and reward so far.
  nn::Matrix start_, z_, plan_, low_level_;
  std::vector<int> t_;
  std::vector<double> reward_;
  std::vector<uint64_t> episode_;
  std::vector<int> needs_;  // scratch: envs choosing a new action this step
  nn::Matrix gather_, decoder_in_;
  uint64_t round_ = 0;
  int64_t env_steps_ = 0, transitions_ = 0, episodes_ = 0, successes_ = 0;
};

}  // namespace spirl::actor
