#include "learner/sac/sac_trainer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>

#include "actor/envs/maze_env_config.h"
#include "common/config/text_config.h"
#include "common/io/tensor_io.h"
#include "common/metrics/metrics_csv.h"
#include "learner/sac/sac_config.h"

namespace spirl::learner {
namespace {

const std::vector<std::string>& Columns() {
  static const std::vector<std::string> columns = {
      "env_steps", "updates",     "success_rate", "return",     "success_rate_stochastic", "return_stochastic",
      "q",         "critic_loss", "kl",           "alpha",      "updates_per_s",           "env_steps_per_s"};
  return columns;
}

}  // namespace

StatusOr<std::unique_ptr<SacTrainer>> SacTrainer::Create(proto::TrainConfig config) {
  SPIRL_RETURN_IF_ERROR(ValidateTrainConfig(&config));
  auto t = std::unique_ptr<SacTrainer>(new SacTrainer(config));
  const bool skills = IsSkillMethod(t->config_.agent().method());
  if (skills) {
    SPIRL_ASSIGN_OR_RETURN(t->skill_, LoadSkillModel(t->config_.skill_model()));
  }
  if (UsesFlatPrior(t->config_.agent().method())) {
    SPIRL_ASSIGN_OR_RETURN(t->flat_prior_, LoadFlatPrior(t->config_.flat_prior()));
  }
  SPIRL_ASSIGN_OR_RETURN(t->env_, actor::MakeMazeEnv(t->config_.env()));
  SPIRL_ASSIGN_OR_RETURN(t->eval_env_, actor::MakeMazeEnv(t->config_.env()));
  const actor::ObsSpec& spec = t->env_->observation_spec();
  if (skills) {
    SPIRL_ASSIGN_OR_RETURN(SkillExecutor executor, SkillExecutor::Create(t->skill_.model.get(), spec));
    t->executor_ = std::make_unique<SkillExecutor>(std::move(executor));
  }
  SPIRL_ASSIGN_OR_RETURN(
      t->agent_, SacAgent::Create(t->config_.agent(), spec, t->env_->action_spec().dim, t->skill_.model.get(),
                                  t->config_.run().seed(), t->flat_prior_.net.get(),
                                  t->flat_prior_.net ? &t->flat_prior_.spec.model() : nullptr));
  t->replay_ = std::make_unique<replay::TransitionRing>(static_cast<int64_t>(t->config_.replay_capacity()), spec.dim,
                                                        t->agent_->action_dim());
  std::error_code ec;
  std::filesystem::create_directories(t->config_.run().run_dir(), ec);
  if (ec) return InternalError("cannot create run directory " + t->config_.run().run_dir() + ": " + ec.message());
  SPIRL_RETURN_IF_ERROR(config::SaveTextConfig(t->RunPath("config.pbtxt"), t->config_));
  t->obs_.resize(spec.dim);
  t->env_->Reset(nn::MixSeed(t->config_.run().seed() ^ 0x5eed), t->obs_);
  return t;
}

int SacTrainer::CollectTransition() {
  nn::Rng rng = root_.Fork("act").Fork(static_cast<uint64_t>(transitions_));
  const std::vector<float> start = obs_;
  nn::Vector action = agent_->Act(start, &rng, /*deterministic=*/false);
  double reward = 0;
  bool done = false;
  int steps = 0;
  const int horizon = executor_ ? executor_->horizon() : 1;
  if (executor_) executor_->Begin(action);
  for (int k = 0; k < horizon && !done; ++k) {
    nn::Vector a = executor_ ? executor_->Action(k, obs_) : action;
    actor::StepResult r = env_->Step(std::span<const float>(a.data(), a.size()), obs_);
    reward += r.reward;
    done = r.done;
    ++steps;
  }
  // Reaching the time limit ends the episode without bootstrapping (the reference's choice).
  replay_->Insert(start, std::span<const float>(action.data(), action.size()), static_cast<float>(reward), obs_, done);
  ++transitions_;
  episode_return_ += reward;
  if (done) {
    ++episodes_;
    episode_return_ = 0;
    env_->Reset(nn::MixSeed(config_.run().seed() * 7919ULL + static_cast<uint64_t>(episodes_)), obs_);
  }
  return steps;
}

std::pair<bool, double> SacTrainer::EvalEpisode(bool deterministic, uint64_t seed) {
  std::vector<float> obs(eval_env_->observation_spec().dim);
  eval_env_->Reset(seed, obs);
  nn::Rng rng(seed);
  double ret = 0;
  bool done = false, success = false;
  while (!done) {
    nn::Vector action = agent_->Act(obs, &rng, deterministic);
    const int horizon = executor_ ? executor_->horizon() : 1;
    if (executor_) executor_->Begin(action);
    for (int k = 0; k < horizon && !done; ++k) {
      nn::Vector a = executor_ ? executor_->Action(k, obs) : action;
      actor::StepResult r = eval_env_->Step(std::span<const float>(a.data(), a.size()), obs);
      ret += r.reward;
      done = r.done;
      success = success || r.info.success;
    }
  }
  return {success, ret};
}

EvalResult SacTrainer::Evaluate(bool deterministic, uint64_t round) {
  EvalResult result;
  const int n = static_cast<int>(config_.eval_episodes());
  for (int e = 0; e < n; ++e) {
    auto [success, ret] = EvalEpisode(deterministic, nn::MixSeed(round * 1000 + static_cast<uint64_t>(e) +
                                                                 (deterministic ? 0 : 500)));
    result.success_rate += success ? 1.0 / n : 0.0;
    result.mean_return += ret / n;
  }
  result.episodes = n;
  return result;
}

Status SacTrainer::SaveCheckpoint() {
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(agent_->CheckpointTensors(), &set));
  set.set_model("sac_agent");
  set.set_version(static_cast<uint64_t>(updates_));
  return io::SaveTensorSet(RunPath("agent.spirlts"), set);
}

StatusOr<EvalResult> SacTrainer::Run(const std::atomic<bool>* stop) {
  SPIRL_ASSIGN_OR_RETURN(metrics::MetricsCsv csv, metrics::MetricsCsv::Create(RunPath("metrics.csv"), Columns()));
  using Clock = std::chrono::steady_clock;
  // Warm-up from the (prior-initialised) policy; its steps are not counted.
  while (transitions_ < static_cast<int64_t>(config_.warmup_transitions())) total_steps_ += CollectTransition();
  spdlog::info("warm-up: {} transitions, {} env steps, {} episodes", transitions_, total_steps_, episodes_);

  const int64_t budget = static_cast<int64_t>(config_.env_steps());
  int64_t next_eval = 0;
  uint64_t round = 0;
  SacMetrics window;
  int window_updates = 0;
  auto interval_start = Clock::now();
  int64_t interval_steps = 0, interval_updates = 0;
  EvalResult last;
  while (true) {
    if (env_steps_ >= next_eval || env_steps_ >= budget) {
      EvalResult det = Evaluate(true, round), sto = Evaluate(false, round);
      ++round;
      const double seconds = std::max(1e-9, std::chrono::duration<double>(Clock::now() - interval_start).count());
      const double n = std::max(1, window_updates);
      SPIRL_RETURN_IF_ERROR(csv.Append({static_cast<double>(env_steps_), static_cast<double>(updates_), det.success_rate,
                                        det.mean_return, sto.success_rate, sto.mean_return, window.q / n,
                                        window.critic_loss / n, window.divergence / n, agent_->alpha(),
                                        interval_updates / seconds, interval_steps / seconds}));
      spdlog::info("env steps {}/{}  updates {}  success {:.2f} (stochastic {:.2f})  return {:.1f}  q {:.2f}  "
                   "critic {:.4f}  kl {:.3f}  alpha {:.4f}  | {:.0f} updates/s {:.0f} env steps/s",
                   env_steps_, budget, updates_, det.success_rate, sto.success_rate, det.mean_return, window.q / n,
                   window.critic_loss / n, window.divergence / n, agent_->alpha(), interval_updates / seconds,
                   interval_steps / seconds);
      window = SacMetrics{};
      window_updates = 0;
      interval_start = Clock::now();
      interval_steps = interval_updates = 0;
      last = det;
      next_eval += static_cast<int64_t>(config_.eval_every());
      if (env_steps_ >= budget) break;
    }
    if (stop != nullptr && stop->load()) {
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
      return CancelledError("stopped at " + std::to_string(env_steps_) + " env steps; agent.spirlts written");
    }
    const int steps = CollectTransition();
    env_steps_ += steps;
    total_steps_ += steps;
    interval_steps += steps;
    for (uint32_t u = 0; u < config_.updates_per_transition(); ++u) {
      nn::Rng rng = root_.Fork("update").Fork(static_cast<uint64_t>(updates_));
      replay::TransitionBatch batch = replay_->Sample(static_cast<int>(config_.agent().batch_size()), &rng);
      SacMetrics m = agent_->Update(batch, &rng);
      if (!std::isfinite(m.critic_loss) || !std::isfinite(m.policy_loss)) {
        return InternalError("SAC update " + std::to_string(updates_) + " produced a non-finite loss");
      }
      ++updates_;
      ++interval_updates;
      window.q += m.q;
      window.critic_loss += m.critic_loss;
      window.divergence += m.divergence;
      ++window_updates;
    }
  }
  SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
  return last;
}

}  // namespace spirl::learner
