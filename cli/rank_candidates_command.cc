// `spirl rank-candidates RUN_DIR -o CSV`: do a run's critics rank the choices its policy could
// make as their outcomes do? At every N-th decision of a few stochastic episodes, K candidates
// drawn from the policy are scored by the critics and by rolling each out in a copy of the
// scene (train/candidate_ranking.h). Prints the summary, writes one CSV row per candidate.

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "common/logging/logging.h"
#include "train/candidate_ranking.h"

namespace spirl::cli {
namespace {

struct RankCandidatesFlags {
  std::string run;
  std::string agent;
  std::string out;
  train::CandidateRankingOptions options;
};

int RunRankCandidates(const RankCandidatesFlags& flags) {
  if (Status s = logging::InitLogging("warn", "rank-candidates"); !s.ok()) {
    std::fprintf(stderr, "spirl rank-candidates: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  auto ranked = train::RankCandidates(flags.run, flags.agent, flags.options);
  if (!ranked.ok()) {
    std::fprintf(stderr, "spirl rank-candidates: %s\n", ranked.status().ToString().c_str());
    return ranked.status().code() == StatusCode::kInvalidArgument ||
                   ranked.status().code() == StatusCode::kFailedPrecondition
               ? kExitUsage
               : kExitFailure;
  }
  if (Status s = train::WriteCandidateRankingCsv(flags.out, *ranked); !s.ok()) {
    std::fprintf(stderr, "spirl rank-candidates: %s\n", s.ToString().c_str());
    return kExitFailure;
  }
  const train::CandidateRankingSummary sum =
      train::SummarizeRanking(*ranked, flags.options.rollouts);
  std::fprintf(
      stderr,
      "rank-candidates: %d decisions x %d candidates: Spearman(Q, soft return) %.3f; "
      "argmax Q has the best return at %.0f%% of decisions (chance %.0f%%)\n"
      "rank-candidates: soft return over the candidates' mean: best %.1f, argmax Q's "
      "%.1f (candidates' std %.1f, of which rollout noise %.1f); mean Q - soft return %.1f\n",
      sum.decisions, flags.options.candidates, sum.spearman, 100.0 * sum.argmax_q_best,
      100.0 / flags.options.candidates, sum.gain_available, sum.gain_by_q, sum.return_spread,
      sum.rollout_noise, sum.q_minus_soft);
  std::printf(
      "{\"run\":\"%s\",\"decisions\":%d,\"candidates\":%d,\"spearman\":%.4f,\"argmax_q_best\":"
      "%.4f,\"gain_available\":%.3f,\"gain_by_q\":%.3f,\"return_spread\":%.3f,\"q_minus_soft\":"
      "%.3f,\"rollout_noise\":%.3f}\n",
      flags.run.c_str(), sum.decisions, flags.options.candidates, sum.spearman, sum.argmax_q_best,
      sum.gain_available, sum.gain_by_q, sum.return_spread, sum.q_minus_soft, sum.rollout_noise);
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    rank_candidates, "rank-candidates",
    "Do a run's critics rank its policy's candidate choices as their rolled-out returns do?", 34,
    [](CLI::App* app) {
      auto flags = std::make_shared<RankCandidatesFlags>();
      app->add_option("run", flags->run, "`spirl train` run directory (its config.pbtxt)")
          ->required()
          ->check(CLI::ExistingDirectory);
      app->add_option("-o,--out", flags->out, "CSV file to write, one row per candidate")
          ->required();
      app->add_option("--agent", flags->agent,
                      "Agent file with the critics instead of <run>/agent.spirlts (e.g. "
                      "<run>/agents/agent_<steps>.spirlts of keep_eval_agents, or the checkpoint)");
      app->add_option("--episodes", flags->options.episodes, "Stochastic episodes to play (3)");
      app->add_option("--candidates", flags->options.candidates,
                      "Candidates drawn from the policy per ranked decision (8)");
      app->add_option("--every", flags->options.every, "Rank every N-th decision (5)");
      app->add_option("--rollouts", flags->options.rollouts,
                      "Continuations averaged per candidate, their seeds shared by all (1)");
      app->add_option("--seed", flags->options.seed, "Seed of the episode set (0)");
      app->footer(
          "Each candidate is executed in a copy of the scene and the stochastic policy then\n"
          "plays to the episode's end with the same seed for every candidate, so candidates\n"
          "differ by their first choice. Columns: episode, decision, step, candidate, q_min\n"
          "(the smaller critic's Q), discounted_return, soft_return (minus alpha D(s) at each\n"
          "later decision: what Q fits), score (the episode's score at its end). The summary:\n"
          "mean Spearman correlation of Q and soft return over each decision's candidates, how\n"
          "often the argmax-Q candidate has the best return, and how much return the best\n"
          "candidate and the argmax-Q one have over the candidates' mean. Needs a domain whose\n"
          "scenes can be copied (block stacking) and an agent file with its critics.");
      return [flags] { return RunRankCandidates(*flags); };
    });

}  // namespace spirl::cli
