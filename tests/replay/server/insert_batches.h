#pragma once
// Insert batches for the replay server's record and validation tests: a small env spec and
// a well-formed InsertBatch of `count` rows whose values say where they came from.

#include <cstdint>

#include "proto/service.pb.h"

namespace spirl::replay {

// An env spec of `obs` observation and `act` action dimensions, horizon 10.
inline proto::EnvSpec TestSpec(uint32_t obs, uint32_t act) {
  proto::EnvSpec s;
  s.set_obs_dim(obs);
  s.set_action_dim(act);
  s.set_horizon(10);
  return s;
}

// `count` rows: obs 100 i + j (next_obs + 0.5), action -(10 i + j), reward 2 i, done on odd
// rows, env steps 10 + i, policy version 7 + i.
inline proto::InsertBatch TestBatch(const proto::EnvSpec& spec, uint32_t count) {
  proto::InsertBatch b;
  b.set_client_id("actor-0");
  b.set_sequence(1);
  b.set_count(count);
  for (uint32_t i = 0; i < count; ++i) {
    for (uint32_t j = 0; j < spec.obs_dim(); ++j) {
      b.add_obs(static_cast<float>(100 * i + j));
      b.add_next_obs(static_cast<float>(100 * i + j) + 0.5f);
    }
    for (uint32_t j = 0; j < spec.action_dim(); ++j) b.add_action(-static_cast<float>(10 * i + j));
    b.add_reward(static_cast<float>(i) * 2.0f);
    b.add_done(i % 2 == 1 ? 1.0f : 0.0f);
    b.add_env_steps(10 + i);
    b.add_policy_version(7 + i);
  }
  return b;
}

}  // namespace spirl::replay
