#include "learner/sac/q_health_monitor.h"

#include <algorithm>
#include <sstream>

namespace spirl::learner {

std::optional<std::string> QHealthMonitor::Record(const SacAgent& agent, const SacMetrics& m,
                                                  int64_t update) {
  ++updates_;
  q_min_ = std::min(q_min_, m.q_min);
  q_max_ = std::max(q_max_, m.q_max);
  divergence_std_sum_ += m.divergence_std;
  if (!agent.OutOfBounds(m)) {
    consecutive_ = 0;
    return SharpPriorWarning(m, update);
  }
  ++out_of_bounds_;
  ++consecutive_;
  std::ostringstream what;
  what << "update " << update << ": the critics' Q over the batch is [" << m.q_min << ", "
       << m.q_max << "], beyond what the task's rewards allow, " << ToString(agent.q_bounds())
       << ", by more than " << agent.q_bounds().margin();
  const bool kl_method = agent.HasDivergenceCost();
  if (kl_method) {
    what << " (lowest soft value at alpha " << agent.alpha() << ": " << agent.SoftQLow() << ")";
  } else {
    what << " (highest soft value with the entropy bonus: " << agent.SoftQHigh() << ")";
  }
  last_ = what.str();
  if (warned_) return SharpPriorWarning(m, update);
  warned_ = true;
  return last_ +
         (kl_method ? ": the critics are diverging (guards: agent { kl_estimate: KL_ANALYTIC "
                      "clip_q_target: true alpha_max: ... }; "
                    : ": the critics overestimate (no policy's entropy bonus pays this much; ") +
         "stop_on_q_out_of_bounds: true stops such a run)";
}

std::optional<std::string> QHealthMonitor::SharpPriorWarning(const SacMetrics& m, int64_t update) {
  if (prior_warned_ || !(m.prior_sharp_fraction > 0.01)) return std::nullopt;
  prior_warned_ = true;
  std::ostringstream what;
  what << "update " << update << ": the prior's std is below " << kSharpPriorStd << " in "
       << 100.0 * m.prior_sharp_fraction
       << "% of the batch's (state, dimension) entries: a KL to a prior this sharp explodes as "
          "soon as the policy moves there; pretrain the prior with a floor on its std "
          "(model.log_std_min, e.g. -2.3 for std >= 0.1)";
  return what.str();
}

std::string QHealthMonitor::StopMessage() const {
  return "stopping: Q stayed outside the bounds the task's rewards allow for " +
         std::to_string(consecutive_) +
         " updates in a row (stop_on_q_out_of_bounds); last: " + last_;
}

void QHealthMonitor::NewWindow() {
  updates_ = out_of_bounds_ = 0;
  q_min_ = kInf;
  q_max_ = -kInf;
  divergence_std_sum_ = 0;
  warned_ = false;
}

}  // namespace spirl::learner
