// Tests of model::PriorDistribution's tempered samples: the same draw as Sample at
// temperature 1, the drawn component's mean at 0, and the spread scaled in between.

#include "common/model/prior_distribution.h"

#include <gtest/gtest.h>

#include <vector>

#include "common/nn/ops.h"
#include "common/nn/random.h"

namespace spirl::model {
namespace {

constexpr int kLatent = 3;
constexpr int kBatch = 400;

// A 2-component mixture whose components' means lie far apart (+-5 in every dimension), so a
// sample's component can be read from its sign; weights 0.25 / 0.75 in every column.
nn::GaussianMixture FarApartMixture(nn::Tape& tape) {
  const int k = 2;
  nn::Matrix out(nn::GaussianMixture::OutputRows(k, kLatent), kBatch);
  for (int c = 0; c < k; ++c) {
    out.middleRows(2 * c * kLatent, kLatent).setConstant(c == 0 ? -5.0f : 5.0f);
    out.middleRows((2 * c + 1) * kLatent, kLatent).setConstant(std::log(0.5f));
  }
  out.row(2 * k * kLatent).setConstant(0.0f);
  out.row(2 * k * kLatent + 1).setConstant(std::log(3.0f));
  return nn::GaussianMixture::FromNetworkOutput(tape.Constant(out), k, kLatent);
}

nn::DiagGaussian Gaussian(nn::Tape& tape) {
  nn::Matrix stacked(2 * kLatent, kBatch);
  nn::Rng init(3);
  stacked.topRows(kLatent) = init.NormalMatrix(kLatent, kBatch);
  stacked.bottomRows(kLatent) = init.UniformMatrix(kLatent, kBatch, -1.0f, 0.5f);
  return nn::DiagGaussian::FromMeanLogStd(tape.Constant(stacked));
}

TEST(PriorDistributionTest, TemperatureOneIsSampleAndTheSpreadScalesWithTheTemperature) {
  for (bool mixture : {false, true}) {
    SCOPED_TRACE(mixture ? "mixture" : "gaussian");
    nn::Tape tape;
    const PriorDistribution d =
        mixture ? PriorDistribution(FarApartMixture(tape)) : PriorDistribution(Gaussian(tape));
    nn::Rng a(11), b(11), c(11);
    const nn::Matrix z = d.Sample(tape, &a).value();
    EXPECT_EQ(d.SampleAtTemperature(tape, &b, 1.0f), z);
    const nn::Matrix half = d.SampleAtTemperature(tape, &c, 0.5f);
    // The same draw, its deviation from the drawn component's mean halved.
    nn::Matrix mean(kLatent, kBatch);
    for (int col = 0; col < kBatch; ++col) {
      if (!mixture) {
        mean.col(col) = d.gaussian().mean.value().col(col);
      } else {
        mean.col(col).setConstant(z(0, col) < 0.0f ? -5.0f : 5.0f);
      }
    }
    EXPECT_TRUE((half - mean).isApprox(0.5f * (z - mean), 1e-5f));
  }
}

TEST(PriorDistributionTest, TemperatureZeroGivesTheDrawnComponentsMeanInItsProportion) {
  nn::Tape tape;
  const PriorDistribution d(FarApartMixture(tape));
  nn::Rng rng(5);
  const nn::Matrix z = d.SampleAtTemperature(tape, &rng, 0.0f);
  int heavy = 0;
  for (int col = 0; col < kBatch; ++col) {
    const float m = z(0, col);
    ASSERT_TRUE(m == -5.0f || m == 5.0f) << "column " << col << ": " << m;
    EXPECT_TRUE((z.col(col).array() == m).all());
    heavy += m == 5.0f ? 1 : 0;
  }
  // Not the mode (the heavy component everywhere): components drawn 3 : 1; 400 draws put the
  // heavy share within 0.75 +- 0.065 (3 standard deviations).
  EXPECT_NEAR(static_cast<double>(heavy) / kBatch, 0.75, 0.065);
}

}  // namespace
}  // namespace spirl::model
