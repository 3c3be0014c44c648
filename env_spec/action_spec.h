#pragma once
// The action side of an environment's spec.

namespace spirl::envs {

// Bounds and size of a continuous action vector; actions outside [low, high] are clipped.
struct ActionSpec {
  int dim = 0;
  float low = -1.0f;
  float high = 1.0f;
};

}  // namespace spirl::envs
