#pragma once
// CandidateRanking: whether a run's critics rank the choices its policy could make as their
// outcomes do. At every `every`-th decision of episodes the stochastic policy plays, K
// candidates are drawn from the policy at that state; each is scored by the critics (the
// smaller Q) and by what follows when it is executed in a copy of the environment and the
// policy then plays to the episode's end (discounted and soft returns as in value_trace.h,
// the same continuation seed for every candidate so that they differ by their first choice
// only). A critic that ranks well picks, by its argmax, candidates whose returns are the
// best; one that does not leaves SAC's policy nothing to climb. Needs an environment that
// copies its state (Env::CopyStateFrom: block stacking). Plain functions; each call builds
// and owns its models.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl::train {

// One candidate choice at a decision.
struct RankedCandidate {
  double q_min = 0;              // min of the critics' Q(s, candidate)
  double discounted_return = 0;  // sum over decisions k of gamma^k r_k, the candidate's first
  double soft_return = 0;        // ... minus alpha sum_{k >= 1} gamma^k D(s_k): what Q fits
  double score = 0;              // the episode's score at its end (stacked blocks)
  // The returns and score are means over `rollouts` continuations (their seeds shared by all
  // candidates); the soft return's standard deviation over them, its noise:
  double soft_return_std = 0;
};

// The candidates at one decision of a played episode.
struct RankedDecision {
  int episode = 0;
  int decision = 0;  // decisions taken before this one
  int step = 0;      // low-level steps taken before this one
  std::vector<RankedCandidate> candidates;
};

struct CandidateRankingOptions {
  int episodes = 3;
  int candidates = 8;
  int every = 5;     // rank decisions 0, every, 2 every, ...
  int rollouts = 1;  // continuations averaged per candidate
  uint64_t seed = 0;
};

// Plays options.episodes episodes of the run's task with the agent in `agent_path` (default
// <run_dir>/agent.spirlts; it must hold the critics) and ranks candidates at the chosen
// decisions. kInvalidArgument: bad options or an agent file without critics;
// kFailedPrecondition: the domain cannot copy its state.
StatusOr<std::vector<RankedDecision>> RankCandidates(const std::string& run_dir,
                                                     const std::string& agent_path,
                                                     const CandidateRankingOptions& options);

// Over the ranked decisions: how well Q orders the candidates by their soft returns.
struct CandidateRankingSummary {
  int decisions = 0;
  double spearman = 0;        // mean rank correlation of Q and soft return per decision
  double argmax_q_best = 0;   // fraction of decisions whose argmax-Q candidate has the best return
  double gain_available = 0;  // mean (best soft return - mean soft return) over decisions
  double gain_by_q = 0;       // mean (soft return of the argmax-Q candidate - mean soft return)
  double q_minus_soft = 0;    // mean Q - soft return over all candidates
  double return_spread = 0;   // mean over decisions of the candidates' soft returns' std
  double rollout_noise = 0;   // mean over candidates of soft_return_std / sqrt(rollouts)
};
// `rollouts`: the continuations each candidate's returns average (options.rollouts).
CandidateRankingSummary SummarizeRanking(std::span<const RankedDecision> ranked, int rollouts);

// episode,decision,step,candidate,q_min,discounted_return,soft_return,score,soft_return_std
Status WriteCandidateRankingCsv(const std::string& path, std::span<const RankedDecision> ranked);

}  // namespace spirl::train
