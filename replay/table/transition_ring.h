#pragma once
// TransitionRing: a fixed-capacity FIFO store of high-level skill transitions
// (s, z, R_H, s', done) with uniform sampling, for the in-process trainer. Observations are
// stored whole (every part), so the learner picks policy/critic/prior inputs at sample time.
// Not thread-safe: the in-process trainer uses it from one thread.

#include <cstdint>
#include <span>
#include <vector>

#include "common/nn/random.h"
#include "common/nn/tensor.h"

namespace spirl::replay {

// A sampled batch, features x batch.
struct TransitionBatch {
  nn::Matrix obs;       // obs_dim x B
  nn::Matrix action;    // action_dim x B (the executed skill z, or a flat action)
  nn::Matrix reward;    // 1 x B
  nn::Matrix next_obs;  // obs_dim x B
  nn::Matrix done;      // 1 x B; 1 = no bootstrap (terminal or time limit)
  // 1 x B: the bootstrap's discount, gamma^k for a k-step target (SampleNStep); empty = the
  // agent's gamma (one step).
  nn::Matrix discount;
  int size() const { return static_cast<int>(reward.cols()); }
};

// Oldest transitions are overwritten once `capacity` is reached.
class TransitionRing {
 public:
  TransitionRing(int64_t capacity, int obs_dim, int action_dim);

  void Insert(std::span<const float> obs, std::span<const float> action, float reward,
              std::span<const float> next_obs, bool done);
  // `batch_size` transitions drawn uniformly with replacement; size() > 0 required.
  TransitionBatch Sample(int batch_size, nn::Rng* rng) const;
  // n-step targets: the slots drawn as Sample draws them, each transition then extended by
  // up to n - 1 of those inserted right after it, stopping after the first done and at the
  // newest: reward = sum_j gamma^j r_j, next_obs and done of the last one taken, discount =
  // gamma^k for the k taken. Meant for one sequential writer (`spirl train`: one env, whose
  // transitions follow each other); n = 1 gives Sample's batch with discount = gamma.
  TransitionBatch SampleNStep(int batch_size, int n, float gamma, nn::Rng* rng) const;

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }
  int64_t inserted() const { return inserted_; }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }

  // Raw storage (for checkpoints): rows of the columns below, in slot order, plus the cursor.
  nn::Matrix& obs_storage() { return obs_; }
  nn::Matrix& action_storage() { return action_; }
  nn::Matrix& reward_storage() { return reward_; }
  nn::Matrix& next_obs_storage() { return next_obs_; }
  nn::Matrix& done_storage() { return done_; }
  void RestoreCounters(int64_t size, int64_t inserted);

 private:
  // batch_size slots drawn uniformly with replacement (size() > 0 required).
  std::vector<int64_t> DrawSlots(int batch_size, nn::Rng* rng) const;
  TransitionBatch Gather(std::span<const int64_t> slots) const;

  int64_t capacity_;
  int obs_dim_, action_dim_;
  nn::Matrix obs_, action_, reward_, next_obs_, done_;  // one column per slot
  int64_t size_ = 0;
  int64_t inserted_ = 0;
};

}  // namespace spirl::replay
