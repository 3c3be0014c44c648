#pragma once
// Checks an InsertBatch against the replay's EnvSpec before any of it is stored: array
// lengths versus count and the spec ("bad_shape"), NaN / infinite values ("not_finite") and
// discounts outside (0, 1] ("bad_value"), as docs/protocol.md requires.
// Threading: a pure function; safe from any thread.

#include <string>

#include "proto/service.pb.h"

namespace spirl::replay {

struct InsertCheck {
  bool ok = true;
  std::string reason;  // the Stats.rejected key: "bad_shape", "not_finite" or "bad_value"
  std::string
      message;  // what was wrong, e.g. "obs has 59 floats, expected count 2 * obs_dim 30 = 60"
};

InsertCheck ValidateInsertBatch(const proto::InsertBatch& batch, const proto::EnvSpec& spec);

}  // namespace spirl::replay
