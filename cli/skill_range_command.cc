// `spirl skill-range SKILL_MODEL`: where the data's own skills lie in the latent space, and
// the box of agent.skill_squash SKILL_SQUASH_BOX computed from it. Encodes H-step windows of
// the dataset (by default the one the model was pretrained on) to their posterior means and
// prints, per latent dimension, the means' spread, central quantiles and the posterior's own
// standard deviation (stderr), then the config lines of the box (stdout): per dimension the
// central `coverage` of the means, widened by `margin` about its centre, at least
// `min_half_width` either side.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "common/logging/logging.h"
#include "common/model/skill_model_io.h"
#include "learner/pretrain/skill_window_dataset.h"

namespace spirl::cli {
namespace {

struct SkillRangeFlags {
  std::string skill_model;
  std::string dataset;  // empty: the model's own
  int windows = 20000;
  double coverage = 0.99;
  double margin = 2.0;
  double min_half_width = 0.1;
  uint64_t seed = 0;
};

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "spirl skill-range: %s\n", message.c_str());
  return code;
}

// The q-quantile of sorted values (linear interpolation between order statistics).
double Quantile(const std::vector<float>& sorted, double q) {
  const double at = q * static_cast<double>(sorted.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(at));
  const size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (at - static_cast<double>(i)) * (sorted[j] - sorted[i]);
}

std::string Joined(const std::vector<double>& values) {
  std::string out;
  char buffer[32];
  for (size_t i = 0; i < values.size(); ++i) {
    std::snprintf(buffer, sizeof(buffer), "%s%.4g", i ? ", " : "", values[i]);
    out += buffer;
  }
  return out;
}

int RunSkillRange(const SkillRangeFlags& flags) {
  if (flags.windows < 10) return Fail(kExitUsage, "--windows must be >= 10");
  if (!(flags.coverage > 0.0 && flags.coverage < 1.0))
    return Fail(kExitUsage, "--coverage must be in (0, 1)");
  if (!(flags.margin >= 1.0)) return Fail(kExitUsage, "--margin must be >= 1");
  if (!(flags.min_half_width > 0.0)) return Fail(kExitUsage, "--min-half-width must be > 0");
  if (Status s = logging::InitLogging("warn", "skill-range"); !s.ok())
    return Fail(kExitUsage, s.ToString());
  auto loaded = model::LoadSkillModel(flags.skill_model);
  if (!loaded.ok()) return Fail(kExitFailure, loaded.status().ToString());
  model::SkillModel& skills = *loaded->model;
  const proto::SkillModelConfig& m = skills.config();
  const std::string dataset = flags.dataset.empty() ? loaded->spec.dataset() : flags.dataset;
  if (dataset.empty())
    return Fail(kExitUsage, flags.skill_model + " does not name its dataset; pass --dataset");
  auto data = learner::SkillWindowDataset::Load(
      dataset, {.horizon = static_cast<int>(m.horizon()),
                .prior_parts = {m.prior_obs_parts().begin(), m.prior_obs_parts().end()},
                .decoder_parts = {m.decoder_obs_parts().begin(), m.decoder_obs_parts().end()},
                .closed_loop = m.decoder() == proto::SkillModelConfig::CLOSED_LOOP,
                .validation_fraction = 0.0,  // every episode's windows
                .split_seed = 0});
  if (!data.ok()) return Fail(kExitFailure, data.status().ToString());
  if (data->action_dim() != skills.dims().action_dim ||
      data->decoder_state_dim() != skills.dims().decoder_state_dim) {
    return Fail(kExitUsage, dataset + "'s windows (action " + std::to_string(data->action_dim()) +
                                ", decoder state " + std::to_string(data->decoder_state_dim()) +
                                ") do not fit the model (action " +
                                std::to_string(skills.dims().action_dim) + ", decoder state " +
                                std::to_string(skills.dims().decoder_state_dim) + ")");
  }

  const int nz = static_cast<int>(m.latent_dim());
  std::vector<std::vector<float>> means(nz);
  std::vector<double> posterior_std(nz, 0.0);
  nn::Rng rng(flags.seed);
  constexpr int kBatch = 1000;
  for (int done = 0; done < flags.windows; done += kBatch) {
    const int batch = std::min(kBatch, flags.windows - done);
    const model::SkillBatch windows = data->Sample(learner::Split::kTrain, batch, &rng);
    nn::Tape tape;
    const nn::DiagGaussian q = skills.Posterior(tape, windows);
    const nn::Matrix& mean = q.mean.value();
    const nn::Matrix std = q.log_std.value().array().exp().matrix();
    for (int d = 0; d < nz; ++d) {
      for (int b = 0; b < batch; ++b) means[d].push_back(mean(d, b));
      posterior_std[d] += std.row(d).sum();
    }
  }
  const double tail = 0.5 * (1.0 - flags.coverage);
  std::vector<double> low(nz), high(nz);
  std::fprintf(stderr,
               "skill-range: %d windows of %s; posterior means per latent dimension "
               "(central %.3g%%, box = that range x %.3g about its centre, half-width >= %.3g)\n",
               flags.windows, dataset.c_str(), 100.0 * flags.coverage, flags.margin,
               flags.min_half_width);
  std::fprintf(stderr, "%4s %9s %9s %9s %9s %13s %9s %9s\n", "dim", "mean", "sd", "q_low", "q_high",
               "posterior_sd", "box_low", "box_high");
  for (int d = 0; d < nz; ++d) {
    std::vector<float>& v = means[d];
    double sum = 0.0, sum_sq = 0.0;
    for (float x : v) {
      sum += x;
      sum_sq += static_cast<double>(x) * x;
    }
    const double n = static_cast<double>(v.size());
    const double mean = sum / n;
    const double sd = std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
    std::sort(v.begin(), v.end());
    const double q_low = Quantile(v, tail), q_high = Quantile(v, 1.0 - tail);
    const double centre = 0.5 * (q_low + q_high);
    const double half = std::max(flags.min_half_width, flags.margin * 0.5 * (q_high - q_low));
    low[d] = centre - half;
    high[d] = centre + half;
    std::fprintf(stderr, "%4d %9.4f %9.4f %9.4f %9.4f %13.4f %9.4f %9.4f\n", d, mean, sd, q_low,
                 q_high, posterior_std[d] / n, low[d], high[d]);
  }
  std::printf(
      "# agent { ... } lines: `spirl skill-range %s --windows %d --coverage %g --margin %g"
      " --min-half-width %g`\n",
      flags.skill_model.c_str(), flags.windows, flags.coverage, flags.margin, flags.min_half_width);
  std::printf("skill_squash: SKILL_SQUASH_BOX\nskill_low: [%s]\nskill_high: [%s]\n",
              Joined(low).c_str(), Joined(high).c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    skill_range, "skill-range",
    "Where the data's skills lie in latent space, and the SKILL_SQUASH_BOX box built from it", 23,
    [](CLI::App* app) {
      auto flags = std::make_shared<SkillRangeFlags>();
      app->add_option("skill_model", flags->skill_model, "A `spirl pretrain` run directory")
          ->required()
          ->check(CLI::ExistingDirectory);
      app->add_option("--dataset", flags->dataset,
                      "Dataset to encode (default: the one the model was pretrained on)")
          ->check(CLI::ExistingFile);
      app->add_option("--windows", flags->windows,
                      "H-step windows drawn uniformly from the training split (20000)");
      app->add_option("--coverage", flags->coverage,
                      "Central fraction of the posterior means each dimension's box is built "
                      "on (0.99)");
      app->add_option("--margin", flags->margin,
                      "Factor (>= 1) the covered range is widened by about its centre (2): "
                      "the squash's slope falls to 1 - tanh(1 / margin)^2 at the covered "
                      "range's ends");
      app->add_option("--min-half-width", flags->min_half_width,
                      "Smallest half-width of a dimension's box (0.1), for dimensions the "
                      "posterior does not use");
      app->add_option("--seed", flags->seed, "Seed of the window draw (0)");
      app->footer(
          "Prints per latent dimension the posterior means' mean, standard deviation and\n"
          "central quantiles, and the posterior's mean standard deviation (stderr), then the\n"
          "agent config lines of SKILL_SQUASH_BOX (stdout): paste them into a train config's\n"
          "agent { } block. Check what the box does to the data's own skills first, where the\n"
          "domain allows it (`spirl skill-replay --squash box`).");
      return [flags] { return RunSkillRange(*flags); };
    });

}  // namespace spirl::cli
