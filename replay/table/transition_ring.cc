#include "replay/table/transition_ring.h"

#include "common/status.h"

namespace spirl::replay {

TransitionRing::TransitionRing(int64_t capacity, int obs_dim, int action_dim)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      action_dim_(action_dim),
      obs_(obs_dim, capacity),
      action_(action_dim, capacity),
      reward_(1, capacity),
      next_obs_(obs_dim, capacity),
      done_(1, capacity) {
  SPIRL_CHECK(capacity > 0 && obs_dim > 0 && action_dim > 0, "TransitionRing needs positive sizes");
}

void TransitionRing::Insert(std::span<const float> obs, std::span<const float> action, float reward,
                            std::span<const float> next_obs, bool done) {
  SPIRL_CHECK(static_cast<int>(obs.size()) == obs_dim_ &&
                  static_cast<int>(next_obs.size()) == obs_dim_ &&
                  static_cast<int>(action.size()) == action_dim_,
              "transition has the wrong dimensions");
  const int64_t slot = inserted_ % capacity_;
  obs_.col(slot) = Eigen::Map<const nn::Vector>(obs.data(), obs_dim_);
  action_.col(slot) = Eigen::Map<const nn::Vector>(action.data(), action_dim_);
  reward_(0, slot) = reward;
  next_obs_.col(slot) = Eigen::Map<const nn::Vector>(next_obs.data(), obs_dim_);
  done_(0, slot) = done ? 1.0f : 0.0f;
  ++inserted_;
  size_ = std::min(size_ + 1, capacity_);
}

std::vector<int64_t> TransitionRing::DrawSlots(int batch_size, nn::Rng* rng) const {
  SPIRL_CHECK(size_ > 0, "sampling from an empty TransitionRing");
  std::vector<int64_t> slots(static_cast<size_t>(batch_size));
  for (int64_t& slot : slots) {
    slot = static_cast<int64_t>(rng->Uniform01() * static_cast<double>(size_));
  }
  return slots;
}

TransitionBatch TransitionRing::Gather(std::span<const int64_t> slots) const {
  const int batch_size = static_cast<int>(slots.size());
  TransitionBatch b{nn::Matrix(obs_dim_, batch_size), nn::Matrix(action_dim_, batch_size),
                    nn::Matrix(1, batch_size), nn::Matrix(obs_dim_, batch_size),
                    nn::Matrix(1, batch_size)};
  for (int i = 0; i < batch_size; ++i) {
    const int64_t slot = slots[static_cast<size_t>(i)];
    b.obs.col(i) = obs_.col(slot);
    b.action.col(i) = action_.col(slot);
    b.reward(0, i) = reward_(0, slot);
    b.next_obs.col(i) = next_obs_.col(slot);
    b.done(0, i) = done_(0, slot);
  }
  return b;
}

TransitionBatch TransitionRing::Sample(int batch_size, nn::Rng* rng) const {
  return Gather(DrawSlots(batch_size, rng));
}

TransitionBatch TransitionRing::SampleNStep(int batch_size, int n, float gamma,
                                            nn::Rng* rng) const {
  SPIRL_CHECK(n >= 1, "SampleNStep needs n >= 1");
  const std::vector<int64_t> slots = DrawSlots(batch_size, rng);
  TransitionBatch b = Gather(slots);
  b.discount.resize(1, batch_size);
  const int64_t newest = (inserted_ - 1) % capacity_;
  for (int i = 0; i < batch_size; ++i) {
    int64_t slot = slots[static_cast<size_t>(i)];
    float discount = gamma;
    for (int k = 1; k < n && b.done(0, i) == 0.0f && slot != newest; ++k) {
      slot = (slot + 1) % capacity_;
      b.reward(0, i) += discount * reward_(0, slot);
      b.next_obs.col(i) = next_obs_.col(slot);
      b.done(0, i) = done_(0, slot);
      discount *= gamma;
    }
    b.discount(0, i) = discount;
  }
  return b;
}

void TransitionRing::RestoreCounters(int64_t size, int64_t inserted) {
  SPIRL_CHECK(size >= 0 && size <= capacity_ && inserted >= size, "bad TransitionRing counters");
  size_ = size;
  inserted_ = inserted;
}

}  // namespace spirl::replay
