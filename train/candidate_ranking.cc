#include "train/candidate_ranking.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numeric>

#include "common/model/skill_executor.h"
#include "common/nn/random.h"
#include "envs/env_factory.h"
#include "train/policy_evaluation.h"
#include "train/value_trace.h"

namespace spirl::train {
namespace {

// What one decision's execution came to.
struct Played {
  double reward = 0;
  bool done = false;
};

// Executes one high-level action: skill z for H steps through `executor`, or (flat agents,
// null executor) one env action.
Played PlayDecision(envs::Env& env, model::SkillExecutor* executor, const nn::Vector& action,
                    std::vector<float>& obs) {
  Played out;
  if (executor == nullptr) {
    const envs::StepResult r = env.Step(std::span<const float>(action.data(), action.size()), obs);
    return {r.reward, r.done};
  }
  executor->Begin(action);
  for (int t = 0; t < executor->horizon() && !out.done; ++t) {
    const nn::Vector a = executor->Action(t, obs);
    const envs::StepResult r = env.Step(std::span<const float>(a.data(), a.size()), obs);
    out.reward += r.reward;
    out.done = r.done;
  }
  return out;
}

// Ranks (average ranks for ties) of values.
std::vector<double> Ranks(const std::vector<double>& values) {
  std::vector<size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && values[order[j + 1]] == values[order[i]]) ++j;
    for (size_t k = i; k <= j; ++k) ranks[order[k]] = 0.5 * static_cast<double>(i + j);
    i = j + 1;
  }
  return ranks;
}

double Correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

}  // namespace

StatusOr<std::vector<RankedDecision>> RankCandidates(const std::string& run_dir,
                                                     const std::string& agent_path,
                                                     const CandidateRankingOptions& options) {
  if (options.episodes < 1 || options.candidates < 2 || options.every < 1 || options.rollouts < 1) {
    return InvalidArgumentError(
        "candidate ranking: need episodes >= 1, candidates >= 2, every >= 1 and rollouts >= 1");
  }
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<RunWithCritics> run,
                         LoadRunWithCritics(run_dir, agent_path));
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<envs::Env> scratch, envs::MakeEnv(run->config));
  const proto::TrainConfig& config = run->config;
  envs::Env* env = run->env.get();
  learner::SacAgent* agent = run->agent.get();
  model::SkillExecutor* executor = run->executor.get();
  const ObsSpec& spec = env->observation_spec();
  // Q and alpha in the task's reward units (agent.reward_scale scales both).
  const double gamma = config.agent().gamma(), units = agent->reward_scale();
  const double alpha = agent->alpha() / units;
  std::vector<float> obs(spec.dim), scratch_obs(spec.dim);
  std::vector<RankedDecision> ranked;
  for (int e = 0; e < options.episodes; ++e) {
    const uint64_t seed = EvaluationEpisodeSeed(options.seed, e, /*stochastic=*/true);
    nn::Rng act_rng(seed), candidate_rng(nn::MixSeed(seed + 1));
    env->Reset(seed, obs);
    SPIRL_RETURN_IF_ERROR(
        scratch->CopyStateFrom(*env).WithContext("candidate ranking needs a copyable domain"));
    bool done = false;
    int step = 0;
    for (int decision = 0; !done; ++decision) {
      if (decision % options.every == 0) {
        RankedDecision d;
        d.episode = e;
        d.decision = decision;
        d.step = step;
        const nn::Matrix s = Eigen::Map<const nn::Matrix>(obs.data(), spec.dim, 1);
        const uint64_t continuation_seed = nn::MixSeed(seed * 1000003 + decision);
        for (int k = 0; k < options.candidates; ++k) {
          const nn::Vector candidate = agent->Act(obs, &candidate_rng, /*deterministic=*/false);
          RankedCandidate c;
          const nn::Matrix q = agent->CriticValues(s, candidate);
          c.q_min = q.col(0).minCoeff() / units;  // over every critic
          double soft_sq = 0;
          for (int r = 0; r < options.rollouts; ++r) {
            SPIRL_RETURN_IF_ERROR(scratch->CopyStateFrom(*env));
            scratch_obs = obs;
            Played p = PlayDecision(*scratch, executor, candidate, scratch_obs);
            double discounted = p.reward, soft = p.reward, discount = 1.0;
            const uint64_t rollout_seed = nn::MixSeed(continuation_seed + r);
            nn::Rng continuation(rollout_seed), divergence_rng(nn::MixSeed(rollout_seed + 1));
            while (!p.done) {
              discount *= gamma;
              const nn::Matrix next = Eigen::Map<const nn::Matrix>(scratch_obs.data(), spec.dim, 1);
              const double divergence = agent->Divergence(next, &divergence_rng)(0, 0);
              p = PlayDecision(*scratch, executor,
                               agent->Act(scratch_obs, &continuation, /*deterministic=*/false),
                               scratch_obs);
              discounted += discount * p.reward;
              soft += discount * (p.reward - alpha * divergence);
            }
            c.discounted_return += discounted / options.rollouts;
            c.soft_return += soft / options.rollouts;
            c.score += scratch->episode_score().value_or(0.0) / options.rollouts;
            soft_sq += soft * soft / options.rollouts;
          }
          if (options.rollouts > 1) {
            const double var = (soft_sq - c.soft_return * c.soft_return) * options.rollouts /
                               (options.rollouts - 1);
            c.soft_return_std = std::sqrt(std::max(var, 0.0));
          }
          d.candidates.push_back(c);
        }
        ranked.push_back(std::move(d));
      }
      const Played p = PlayDecision(*env, executor, agent->Act(obs, &act_rng, false), obs);
      done = p.done;
      step += executor != nullptr ? executor->horizon() : 1;
    }
  }
  return ranked;
}

CandidateRankingSummary SummarizeRanking(std::span<const RankedDecision> ranked, int rollouts) {
  CandidateRankingSummary out;
  double gap_sum = 0, noise_sum = 0;
  int candidates = 0;
  for (const RankedDecision& d : ranked) {
    if (d.candidates.size() < 2) continue;
    std::vector<double> q, g;
    for (const RankedCandidate& c : d.candidates) {
      q.push_back(c.q_min);
      g.push_back(c.soft_return);
      gap_sum += c.q_min - c.soft_return;
      noise_sum += c.soft_return_std / std::sqrt(static_cast<double>(rollouts));
      ++candidates;
    }
    const double mean_g = std::accumulate(g.begin(), g.end(), 0.0) / g.size();
    double var = 0;
    for (double v : g) var += (v - mean_g) * (v - mean_g);
    const size_t by_q = std::max_element(q.begin(), q.end()) - q.begin();
    const double best = *std::max_element(g.begin(), g.end());
    out.spearman += Correlation(Ranks(q), Ranks(g));
    out.argmax_q_best += g[by_q] == best ? 1.0 : 0.0;
    out.gain_available += best - mean_g;
    out.gain_by_q += g[by_q] - mean_g;
    out.return_spread += std::sqrt(var / (g.size() - 1));
    ++out.decisions;
  }
  if (out.decisions > 0) {
    for (double* v : {&out.spearman, &out.argmax_q_best, &out.gain_available, &out.gain_by_q,
                      &out.return_spread})
      *v /= out.decisions;
  }
  if (candidates > 0) {
    out.q_minus_soft = gap_sum / candidates;
    out.rollout_noise = noise_sum / candidates;
  }
  return out;
}

Status WriteCandidateRankingCsv(const std::string& path, std::span<const RankedDecision> ranked) {
  std::ofstream out(path);
  if (!out) return InternalError("cannot write " + path);
  out << "episode,decision,step,candidate,q_min,discounted_return,soft_return,score,"
         "soft_return_std\n";
  char line[256];
  for (const RankedDecision& d : ranked) {
    for (size_t k = 0; k < d.candidates.size(); ++k) {
      const RankedCandidate& c = d.candidates[k];
      std::snprintf(line, sizeof(line), "%d,%d,%d,%zu,%.6g,%.6g,%.6g,%.6g,%.6g\n", d.episode,
                    d.decision, d.step, k, c.q_min, c.discounted_return, c.soft_return, c.score,
                    c.soft_return_std);
      out << line;
    }
  }
  out.close();
  if (!out) return InternalError("error writing " + path);
  return OkStatus();
}

}  // namespace spirl::train
