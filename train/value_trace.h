#pragma once
// ValueTrace: what a run's critics believe along episodes its policy plays, against what then
// happened. For each decision: both critics' Q(s, a) of the action taken, the divergence D(s)
// the critics' target charges, the reward, and the returns that followed it:
//   discounted  R_t = r_t + gamma (1 - done_t) R_{t+1}
//   soft        G_t = r_t + gamma (1 - done_t) (G_{t+1} - alpha D(s_{t+1}))
// where gamma is per decision and a time limit ends the episode as in training (the critics'
// target does not bootstrap there either), so G is what an exact critic of this policy fits on
// these episodes: Q well above G means the critic overestimates what its policy gets from
// there. `spirl evaluate RUN --agent FILE --value-trace CSV` writes one row per decision.
// The agent file must hold the critics: agent.spirlts, agents/agent_<steps>.spirlts or
// checkpoint.spirlts of `spirl train` (an exported policy has none).
// Threading: plain functions; each call builds and owns its own models.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/model/skill_executor.h"
#include "common/status.h"
#include "envs/env.h"
#include "learner/sac/agent_factory.h"
#include "learner/sac/sac_agent.h"
#include "proto/sac.pb.h"

namespace spirl::train {

// Unpacks the agent file at `path` (agent.spirlts, agents/agent_<steps>.spirlts or
// checkpoint.spirlts of `spirl train`) into `agent`, critics included; kInvalidArgument naming
// the first missing tensor (an exported policy has no critics).
Status LoadAgentWithCritics(const std::string& path, learner::SacAgent* agent);

// A `spirl train` run's task and trained agent, critics included, for the diagnostics that
// play it (value traces, candidate rankings). Members point into `models`: keep the whole.
struct RunWithCritics {
  proto::TrainConfig config;
  std::unique_ptr<envs::Env> env;
  learner::PretrainedModels models;
  std::unique_ptr<learner::SacAgent> agent;
  std::unique_ptr<model::SkillExecutor> executor;  // skill methods; null for flat agents
};
// Loads <run_dir>'s validated config, its environment and pretrained models, and the agent in
// `agent_path` (default <run_dir>/agent.spirlts) with its critics (LoadAgentWithCritics).
StatusOr<std::unique_ptr<RunWithCritics>> LoadRunWithCritics(const std::string& run_dir,
                                                             const std::string& agent_path);

// One decision of a traced episode.
struct TracedDecision {
  int episode = 0;
  int step = 0;                 // low-level steps taken before this decision
  std::vector<float> position;  // the observation's "position" part (empty without one)
  double q0 = 0, q1 = 0;        // the first two critics' Q(s, a)
  double q_min = 0;             // min over every critic's Q(s, a)
  double divergence = 0;        // D(s): the KL to the prior, or log pi for entropy methods
  double reward = 0;            // summed over the decision's low-level steps
  bool done = false;            // the episode ended within this decision
  double discounted_return = 0, soft_return = 0;  // R_t and G_t above
};

struct ValueTraceOptions {
  int episodes = 5;
  uint64_t seed = 0;        // episode e's seed: EvaluationEpisodeSeed(seed, e, stochastic)
  bool stochastic = false;  // the policy's samples instead of its mean
  // Another agent file of the same run whose critics (and alpha, for D and G) judge the
  // episodes instead of the acting agent's own: e.g. an earlier agent's critics along a later
  // agent's path, to see whether they already believed it. "" = the acting agent's.
  std::string critic_agent_path;
};

// Fills discounted_return and soft_return of one episode's decisions, in order, from their
// rewards, done flags and divergences. A last decision without `done` (a cut-off trace) is
// treated as terminal.
void ComputeReturns(std::span<TracedDecision> episode, double gamma, double alpha);

// Plays options.episodes episodes of the run's task with the agent in `agent_path` (default
// <run_dir>/agent.spirlts) and traces them. kInvalidArgument: episodes < 1, or the file lacks
// the critics (naming the first missing tensor); errors of loading the run as `spirl evaluate`.
StatusOr<std::vector<TracedDecision>> TraceValues(const std::string& run_dir,
                                                  const std::string& agent_path,
                                                  const ValueTraceOptions& options);

// episode,step,position...,q0,q1,q_min,divergence,reward,done,discounted_return,soft_return
// (position_0.. columns only when the decisions have a position).
Status WriteValueTraceCsv(const std::string& path, std::span<const TracedDecision> trace);

}  // namespace spirl::train
