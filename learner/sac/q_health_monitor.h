#pragma once
// QHealthMonitor: watches a learner's critics between two metrics rows: Q's range over the
// window (for the metrics file) and whether Q stays inside the bounds the task's rewards allow
// (SacAgent::OutOfBounds). A run whose Q leaves them is diverging (kitchen seed 1 of the
// first comparison: Q ~6,400 where no episode returns more than 4); the monitor says so once
// per window and, after kPatience out-of-bounds updates in a row, that the run should stop.
// It also says, once per run, when the KL's prior is sharp (std below kSharpPriorStd) in more
// than 1% of a batch's entries: a KL to it explodes as soon as the policy moves (the flat
// prior on block stacking, docs/results.md 4.00). Not thread-safe.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "learner/sac/sac_agent.h"

namespace spirl::learner {

class QHealthMonitor {
 public:
  static constexpr int64_t kPatience = 1000;

  // Records update number `update` of `agent` with metrics `m`. Returns a warning the first
  // time in a window that Q is out of bounds, else the first time in the run that the prior is
  // sharp.
  std::optional<std::string> Record(const SacAgent& agent, const SacMetrics& m, int64_t update);
  // Q has been out of bounds for kPatience updates in a row.
  bool exhausted() const { return consecutive_ >= kPatience; }
  // Why a run stops when exhausted(), naming the last range and the bounds.
  std::string StopMessage() const;
  // Starts the next window (after its metrics row is written).
  void NewWindow();

  // The window's extremes of the critics' Q over all batches and the mean spread of D over a
  // batch; NaN for an empty window.
  double q_min() const { return updates_ > 0 ? q_min_ : kNaN; }
  double q_max() const { return updates_ > 0 ? q_max_ : kNaN; }
  double divergence_std() const { return updates_ > 0 ? divergence_std_sum_ / updates_ : kNaN; }
  int64_t out_of_bounds_updates() const { return out_of_bounds_; }  // in this window

 private:
  // The sharp-prior warning, the first time in the run that `m` shows one.
  std::optional<std::string> SharpPriorWarning(const SacMetrics& m, int64_t update);

  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  int64_t updates_ = 0, out_of_bounds_ = 0, consecutive_ = 0;
  double q_min_ = kInf, q_max_ = -kInf, divergence_std_sum_ = 0;
  bool warned_ = false, prior_warned_ = false;
  std::string last_;  // the last out-of-bounds description
};

}  // namespace spirl::learner
