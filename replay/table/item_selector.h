#pragma once
// ItemSelector: the strategy interface a Table uses to choose keys, once for sampling (which
// item Sample returns) and once for removal (which item is evicted when the table is full),
// as in Reverb. Implementations: UniformSelector, PrioritizedSelector, FifoSelector.

#include <cstdint>
#include <string>

#include "common/nn/random.h"
#include "common/status.h"

namespace spirl::replay {

// Keys are assigned by the Table, unique and monotonically increasing.
using Key = uint64_t;

// A chosen key and the probability with which it was chosen (for importance weights).
struct KeyWithProbability {
  Key key = 0;
  double probability = 0.0;
};

// Returns OK when `priority` is finite and >= 0, InvalidArgument naming it otherwise.
Status ValidatePriority(double priority);

// Returns an index uniformly distributed in [0, n) without modulo bias; n > 0 required.
uint64_t UniformIndex(nn::Rng* rng, uint64_t n);

// Threading: not thread-safe; the owning Table calls every method with its mutex held.
class ItemSelector {
 public:
  virtual ~ItemSelector() = default;

  // Adds `key`. Errors: InvalidArgument if the key is already present or the priority is
  // negative, NaN or infinite. On error the selector is unchanged.
  virtual Status Insert(Key key, double priority) = 0;

  // Changes the priority of `key`. Errors: NotFound if absent, InvalidArgument for a bad
  // priority. On error the selector is unchanged.
  virtual Status Update(Key key, double priority) = 0;

  // Removes `key`. Errors: NotFound if absent.
  virtual Status Delete(Key key) = 0;

  // Chooses a present key. size() > 0 is required (checked).
  virtual KeyWithProbability Sample(nn::Rng* rng) = 0;

  // Removes every key.
  virtual void Clear() = 0;

  virtual int64_t size() const = 0;

  // Names the strategy and its parameters, e.g. "PrioritizedSelector(alpha=0.6)".
  virtual std::string DebugString() const = 0;
};

}  // namespace spirl::replay
