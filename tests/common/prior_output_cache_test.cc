// The prior-output cache: the same bits as computing, whichever batch a state arrives in,
// hits for states it holds, no wrong hit when states share a slot, and no storage at 0.

#include "common/model/prior_output_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "common/config/config_errors.h"
#include "common/model/skill_model_config.h"
#include "common/nn/tape.h"

namespace spirl::model {
namespace {

struct Prior {
  proto::SkillModelConfig config;
  std::unique_ptr<SkillPriorNet> net;
  Prior() {
    config.set_latent_dim(3);
    config.set_hidden(24);
    config.set_prior_layers(3);
    config::ConfigErrors errors;
    ResolveSkillModelConfig(&config, "test", errors);
    nn::Rng rng(7);
    net = std::make_unique<SkillPriorNet>("prior", config, 5, &rng);
    // Non-trivial BatchNorm statistics, as pretraining leaves them.
    nn::Tape tape;
    for (int i = 0; i < 10; ++i) net->Forward(tape, tape.Constant(rng.NormalMatrix(5, 32)), true);
  }
  nn::Matrix Direct(const nn::Matrix& input) {
    nn::Tape tape;
    return net->Output(tape, tape.Constant(input), false).value();
  }
};

bool SameBits(const nn::Matrix& a, const nn::Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
}

TEST(PriorOutputCacheTest, MatchesTheNetworkAndRepeatsItsOwnBitsInAnyBatch) {
  Prior prior;
  nn::Rng rng(1);
  const nn::Matrix states = rng.NormalMatrix(5, 40);
  PriorOutputCache cache(prior.net.get(), 64);
  const nn::Matrix first = cache.Outputs(states);
  EXPECT_EQ(cache.misses(), 40u);
  EXPECT_EQ(cache.hits(), 0u);
  // The network's own full-batch output, up to the products' summation order.
  EXPECT_TRUE(first.isApprox(prior.Direct(states), 1e-5f));
  // Columns in another order and beside new states: the known ones hit, with the same bits.
  nn::Matrix mixed(5, 30);
  for (int j = 0; j < 20; ++j) mixed.col(j) = states.col(39 - 2 * j);
  mixed.rightCols(10) = rng.NormalMatrix(5, 10);
  const nn::Matrix again = cache.Outputs(mixed);
  for (int j = 0; j < 20; ++j) EXPECT_TRUE(SameBits(again.col(j), first.col(39 - 2 * j))) << j;
  EXPECT_GE(cache.hits(), 10u);  // 20 known states in 64 slots; collisions may evict a few
  // A cache that keeps nothing computes every column, to the same bits.
  PriorOutputCache none(prior.net.get(), 0);
  EXPECT_TRUE(SameBits(none.Outputs(mixed), again));
  EXPECT_EQ(none.hits(), 0u);
  EXPECT_EQ(none.misses(), 30u);
}

TEST(PriorOutputCacheTest, StatesSharingASlotNeverReturnEachOthersOutput) {
  Prior prior;
  nn::Rng rng(2);
  const nn::Matrix a = rng.NormalMatrix(5, 1), b = rng.NormalMatrix(5, 1);
  PriorOutputCache one_slot(prior.net.get(), 1);
  const nn::Matrix out_a = one_slot.Outputs(a), out_b = one_slot.Outputs(b);
  ASSERT_FALSE(out_a.isApprox(out_b));
  EXPECT_TRUE(SameBits(one_slot.Outputs(a), out_a));  // b had evicted a: computed again
  EXPECT_TRUE(SameBits(one_slot.Outputs(a), out_a));  // now held: a hit
  EXPECT_EQ(one_slot.misses(), 3u);
  EXPECT_EQ(one_slot.hits(), 1u);
  // States that differ in one bit of one feature are different states.
  nn::Matrix a_nudged = a;
  a_nudged(4, 0) = std::nextafter(a(4, 0), 10.0f);
  one_slot.Outputs(a_nudged);
  EXPECT_EQ(one_slot.misses(), 4u);
  // Two slots (one set of two ways): both states held; a third replaces the older one.
  const nn::Matrix c = rng.NormalMatrix(5, 1);
  PriorOutputCache two(prior.net.get(), 2);
  two.Outputs(a);
  two.Outputs(b);
  two.Outputs(a);
  two.Outputs(b);
  EXPECT_EQ(two.hits(), 2u);
  two.Outputs(c);  // replaces a
  EXPECT_TRUE(SameBits(two.Outputs(b), out_b));
  EXPECT_EQ(two.hits(), 3u);
  EXPECT_TRUE(SameBits(two.Outputs(a), out_a));  // a was replaced: computed again
  EXPECT_EQ(two.misses(), 4u);
  // After Clear() nothing is held.
  one_slot.Clear();
  EXPECT_TRUE(SameBits(one_slot.Outputs(a), out_a));
  EXPECT_EQ(one_slot.misses(), 5u);
}

TEST(PriorOutputCacheTest, MoreStatesThanAChunkAreAllComputed) {
  Prior prior;
  nn::Rng rng(3);
  const nn::Matrix states = rng.NormalMatrix(5, 3 * PriorOutputCache::kChunkColumns + 5);
  PriorOutputCache cache(prior.net.get(), 256);
  const nn::Matrix out = cache.Outputs(states);
  // Each column is what the same state alone gives.
  for (int j = 0; j < states.cols(); j += 7) {
    PriorOutputCache alone(prior.net.get(), 0);
    EXPECT_TRUE(SameBits(alone.Outputs(states.col(j)), out.col(j))) << j;
  }
}

}  // namespace
}  // namespace spirl::model
