// `spirl value-trace RUN_DIR -o CSV`: plays a few episodes with a `spirl train` run's agent and
// writes, per decision, the critics' Q of the action taken beside the returns that followed
// (train/value_trace.h): the check of whether a critic's values are what its policy gets.

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "common/logging/logging.h"
#include "train/value_trace.h"

namespace spirl::cli {
namespace {

struct ValueTraceFlags {
  std::string run;
  std::string agent;
  std::string critic_agent;
  std::string out;
  std::string mode = "deterministic";
  int episodes = 5;
  uint64_t seed = 0;
};

int FailValueTrace(int code, const std::string& message) {
  std::fprintf(stderr, "spirl value-trace: %s\n", message.c_str());
  return code;
}

int RunValueTrace(const ValueTraceFlags& flags) {
  if (flags.episodes < 1 || flags.episodes > 10000) {
    return FailValueTrace(
        kExitUsage, "--episodes must be in [1, 10000], got " + std::to_string(flags.episodes));
  }
  if (Status s = logging::InitLogging("warn", "value-trace"); !s.ok())
    return FailValueTrace(kExitUsage, s.ToString());
  train::ValueTraceOptions options;
  options.episodes = flags.episodes;
  options.seed = flags.seed;
  options.stochastic = flags.mode == "stochastic";
  options.critic_agent_path = flags.critic_agent;
  auto trace = train::TraceValues(flags.run, flags.agent, options);
  if (!trace.ok()) {
    return FailValueTrace(
        trace.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure,
        trace.status().ToString());
  }
  if (Status s = train::WriteValueTraceCsv(flags.out, *trace); !s.ok())
    return FailValueTrace(kExitFailure, s.ToString());
  // Per episode: the first decision's Q against its return, and the mean gap over the episode.
  for (int e = 0; e < flags.episodes; ++e) {
    double gap = 0, first_q = 0, first_g = 0, ret = 0;
    int n = 0;
    for (const train::TracedDecision& d : *trace) {
      if (d.episode != e) continue;
      const double q = std::min(d.q0, d.q1);
      if (n == 0) first_q = q, first_g = d.soft_return;
      gap += q - d.soft_return;
      ret += d.reward;
      ++n;
    }
    std::fprintf(stderr,
                 "value-trace: episode %d: %d decisions, return %.1f; at the start Q %.2f vs soft "
                 "return %.2f; mean Q - soft return %.2f\n",
                 e, n, ret, first_q, first_g, n > 0 ? gap / n : 0.0);
  }
  std::fprintf(stderr, "value-trace: %zu decisions written to %s\n", trace->size(),
               flags.out.c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    value_trace, "value-trace",
    "Trace a run's critics along its policy's episodes: Q against the returns that followed", 33,
    [](CLI::App* app) {
      auto flags = std::make_shared<ValueTraceFlags>();
      app->add_option("run", flags->run, "`spirl train` run directory (its config.pbtxt)")
          ->required()
          ->check(CLI::ExistingDirectory);
      app->add_option("-o,--out", flags->out, "CSV file to write, one row per decision")
          ->required();
      app->add_option("--agent", flags->agent,
                      "Agent file with the critics instead of <run>/agent.spirlts (e.g. "
                      "<run>/agents/agent_850000.spirlts of --keep-agents, or the checkpoint)");
      app->add_option("--critic-agent", flags->critic_agent,
                      "Judge with this agent file's critics (and alpha) instead of the acting "
                      "agent's: e.g. an earlier agent's critics along a later agent's path");
      app->add_option("--episodes", flags->episodes, "Episodes to play (default 5)");
      app->add_option("--seed", flags->seed,
                      "Seed of the episode set, as `spirl evaluate --seed` (default 0)");
      app->add_option("--mode", flags->mode,
                      "deterministic (the policy's mean, default) or stochastic (its samples)")
          ->check(CLI::IsMember({"deterministic", "stochastic"}));
      app->footer(
          "Columns: episode, step (low-level steps before the decision), position_* (the\n"
          "observation's position part, where the task has one), q0, q1, q_min (the critics'\n"
          "Q of the action taken), divergence (the D(s) the critics' target charges), reward,\n"
          "done, discounted_return (sum of gamma^k r), soft_return (the same with -alpha D at\n"
          "each later decision: what an exact critic of this policy fits). A time limit ends\n"
          "an episode without bootstrapping, as in training. Needs the critics: agent.spirlts,\n"
          "--keep-agents files or checkpoint.spirlts of `spirl train`, not an exported policy.");
      return [flags] { return RunValueTrace(*flags); };
    });

}  // namespace spirl::cli
