#include "train/sac_trainer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <map>

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/io/counters.h"
#include "common/io/tensor_io.h"
#include "common/metrics/metrics_csv.h"
#include "envs/env_factory.h"

namespace spirl::train {
namespace {

std::vector<std::string> Columns(const std::string& score_name) {
  std::vector<std::string> columns = {"env_steps",
                                      "updates",
                                      "success_rate",
                                      "return",
                                      "success_rate_stochastic",
                                      "return_stochastic",
                                      "q",
                                      "critic_loss",
                                      "kl",
                                      "alpha",
                                      "updates_per_s",
                                      "env_steps_per_s",
                                      "train_episodes",
                                      "train_success_rate"};
  if (!score_name.empty()) {
    columns.push_back(score_name);
    columns.push_back(score_name + "_stochastic");
  }
  // Health signals of the window's updates (learner::QHealthMonitor).
  for (const char* c : {"q_min", "q_max", "kl_std", "q_out_of_bounds_updates"})
    columns.push_back(c);
  return columns;
}

}  // namespace

namespace {
constexpr char kMidEpisodeTensor[] = "trainer/mid_episode";
constexpr char kReplaySizeCounter[] = "replay/size";
// Checkpoints written before named counters held the trainer's counters as the columns of
// one 2 x 13 float tensor (common/io/counters.h), in this order.
constexpr char kLegacyCounterTensor[] = "trainer/counters";
const std::vector<std::string>& LegacyCounterOrder() {
  static const std::vector<std::string> order = {
      "trainer/env_steps",       "trainer/total_steps",     "trainer/transitions",
      "trainer/updates",         "trainer/episodes",        "trainer/next_eval",
      "trainer/eval_round",      "trainer/next_checkpoint", "replay/size",
      "replay/inserted",         "trainer/window_updates",  "trainer/window_episodes",
      "trainer/window_successes"};
  return order;
}
}  // namespace

StatusOr<std::unique_ptr<SacTrainer>> SacTrainer::Create(proto::TrainConfig config, bool resume) {
  SPIRL_RETURN_IF_ERROR(config::ValidateTrainConfig(&config));
  auto t = std::unique_ptr<SacTrainer>(new SacTrainer(config));
  const bool skills = config::IsSkillMethod(t->config_.agent().method());
  SPIRL_ASSIGN_OR_RETURN(t->models_, learner::LoadPretrainedModels(t->config_));
  SPIRL_ASSIGN_OR_RETURN(t->env_, envs::MakeEnv(t->config_));
  SPIRL_ASSIGN_OR_RETURN(t->eval_env_, envs::MakeEnv(t->config_));
  SPIRL_ASSIGN_OR_RETURN(t->score_name_, envs::EpisodeScoreName(t->config_));
  const ObsSpec& spec = t->env_->observation_spec();
  if (skills) {
    SPIRL_ASSIGN_OR_RETURN(model::SkillExecutor executor,
                           model::SkillExecutor::Create(t->models_.skill.model.get(), spec));
    t->executor_ = std::make_unique<model::SkillExecutor>(std::move(executor));
  }
  SPIRL_ASSIGN_OR_RETURN(
      t->agent_, learner::CreateSacAgent(t->config_, t->models_, spec, t->env_->action_spec().dim));
  t->replay_ = std::make_unique<replay::TransitionRing>(
      static_cast<int64_t>(t->config_.replay_capacity()), spec.dim, t->agent_->action_dim());
  std::error_code ec;
  std::filesystem::create_directories(t->config_.run().run_dir(), ec);
  if (ec)
    return InternalError("cannot create run directory " + t->config_.run().run_dir() + ": " +
                         ec.message());
  const std::string config_path = t->RunPath("config.pbtxt");
  if (resume) {
    SPIRL_ASSIGN_OR_RETURN(auto stored, config::LoadTextConfig<proto::TrainConfig>(config_path));
    stored.set_env_steps(t->config_.env_steps());
    stored.mutable_run()->set_threads(t->config_.run().threads());  // does not change results
    stored.set_keep_eval_agents(t->config_.keep_eval_agents());     // nor does this
    stored.mutable_run()->set_run_dir(t->config_.run().run_dir());  // a copied or moved run
    if (config::PrintTextConfig(stored) != config::PrintTextConfig(t->config_)) {
      return FailedPreconditionError(
          "--resume: the config differs from the run's " + config_path + " (" +
          config::DescribeConfigDifferences(stored, t->config_) +
          "; only env_steps, run.threads, run.run_dir and keep_eval_agents may change)");
    }
  }
  if (t->config_.keep_eval_agents()) {
    std::filesystem::create_directories(t->RunPath("agents"), ec);
    if (ec) return InternalError("cannot create " + t->RunPath("agents") + ": " + ec.message());
  }
  SPIRL_RETURN_IF_ERROR(config::SaveTextConfig(config_path, t->config_));
  t->runner_.emplace(t->env_.get(), t->executor_.get());
  t->eval_runner_.emplace(t->eval_env_.get(), t->executor_.get());
  if (resume) {
    SPIRL_RETURN_IF_ERROR(t->LoadCheckpoint());
  } else {
    t->next_checkpoint_ = static_cast<int64_t>(t->config_.checkpoint_every());
  }
  t->ResetTrainingEnv();
  if (t->agent_->HasDivergenceCost() && t->agent_->q_bounds().bounded()) {
    spdlog::info(
        "Q bounds the task's rewards allow: {} (clip_q_target: {}, kl_estimate: {})",
        learner::ToString(t->agent_->q_bounds()), t->config_.agent().clip_q_target(),
        t->config_.agent().kl_estimate() == proto::KL_ANALYTIC ? "KL_ANALYTIC" : "KL_SAMPLED");
  }
  return t;
}

void SacTrainer::ResetTrainingEnv() {
  runner_->Reset(nn::MixSeed(config_.run().seed() * 7919ULL + static_cast<uint64_t>(episodes_)));
}

std::pair<int, bool> SacTrainer::CollectTransition(bool with_prior) {
  nn::Rng rng = root_.Fork("act").Fork(static_cast<uint64_t>(transitions_));
  const std::vector<float> start(runner_->obs().begin(), runner_->obs().end());
  const envs::Decision d = runner_->Step([&](std::span<const float> obs) {
    return with_prior ? agent_->ActWithPrior(obs, &rng)
                      : agent_->Act(obs, &rng, /*deterministic=*/false);
  });
  // Reaching the time limit ends the episode without bootstrapping (the reference's choice),
  // unless bootstrap_at_time_limit.
  const bool terminal = d.done && !(config_.bootstrap_at_time_limit() && d.truncated);
  replay_->Insert(start, std::span<const float>(d.action.data(), d.action.size()),
                  static_cast<float>(d.reward), runner_->obs(), terminal);
  ++transitions_;
  at_episode_start_ = d.done;
  if (d.done) {
    ++window_episodes_;
    if (runner_->episode().success) ++window_successes_;
    ++episodes_;
    ResetTrainingEnv();
  }
  return {d.steps, d.done};
}

envs::EpisodeSummary SacTrainer::Evaluate(bool deterministic, uint64_t round) {
  std::vector<envs::EpisodeResult> episodes;
  for (int e = 0; e < static_cast<int>(config_.eval_episodes()); ++e) {
    const uint64_t seed = envs::EvaluationSeed(round, e, !deterministic);
    nn::Rng rng(seed);
    episodes.push_back(eval_runner_->Run(
        seed, [&](std::span<const float> obs) { return agent_->Act(obs, &rng, deterministic); }));
  }
  return envs::SummarizeEpisodes(episodes);
}

Status SacTrainer::SaveAgent(const std::string& path) {
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(agent_->CheckpointTensors(), &set));
  SPIRL_RETURN_IF_ERROR(io::PackCounters(agent_->CheckpointCounters(), &set));
  set.set_model("sac_agent");
  set.set_version(static_cast<uint64_t>(updates_));
  return io::SaveTensorSet(path, set);
}

std::vector<io::NamedCounter> SacTrainer::CheckpointCounters(int64_t* replay_size,
                                                             int64_t* replay_inserted) {
  std::vector<io::NamedCounter> counters = {{"trainer/env_steps", &env_steps_},
                                            {"trainer/total_steps", &total_steps_},
                                            {"trainer/transitions", &transitions_},
                                            {"trainer/updates", &updates_},
                                            {"trainer/episodes", &episodes_},
                                            {"trainer/next_eval", &next_eval_},
                                            {"trainer/eval_round", &eval_round_},
                                            {"trainer/next_checkpoint", &next_checkpoint_},
                                            {kReplaySizeCounter, replay_size},
                                            {"replay/inserted", replay_inserted},
                                            {"trainer/window_updates", &window_updates_},
                                            {"trainer/window_episodes", &window_episodes_},
                                            {"trainer/window_successes", &window_successes_}};
  for (io::NamedCounter& c : agent_->CheckpointCounters()) counters.push_back(std::move(c));
  return counters;
}

std::map<std::string, int64_t> SacTrainer::CounterValues() {
  int64_t replay_size = replay_->size(), replay_inserted = replay_->inserted();
  std::map<std::string, int64_t> values;
  for (const io::NamedCounter& c : CheckpointCounters(&replay_size, &replay_inserted)) {
    values[c.name] = *c.value;
  }
  return values;
}

Status SacTrainer::SaveCheckpoint() {
  std::vector<io::NamedTensor> tensors = agent_->CheckpointTensors();
  nn::Matrix window(1, 3);
  window << static_cast<float>(window_.q), static_cast<float>(window_.critic_loss),
      static_cast<float>(window_.divergence);
  tensors.push_back({"trainer/window", &window});
  // Taken inside an episode (at the budget or on a stop): a resume abandons that episode.
  nn::Matrix mid_episode = nn::Matrix::Constant(1, 1, at_episode_start_ ? 0.0f : 1.0f);
  tensors.push_back({kMidEpisodeTensor, &mid_episode});
  nn::Matrix alpha_peak = agent_->AlphaPeakTensor();
  tensors.push_back({learner::SacAgent::kAlphaPeakTensor, &alpha_peak});
  nn::Matrix obs, action, reward, next_obs, done;
  if (config_.checkpoint_replay()) {
    const Eigen::Index n = replay_->size();
    obs = replay_->obs_storage().leftCols(n);
    action = replay_->action_storage().leftCols(n);
    reward = replay_->reward_storage().leftCols(n);
    next_obs = replay_->next_obs_storage().leftCols(n);
    done = replay_->done_storage().leftCols(n);
    for (auto& [name, m] :
         std::vector<std::pair<std::string, nn::Matrix*>>{{"replay/obs", &obs},
                                                          {"replay/action", &action},
                                                          {"replay/reward", &reward},
                                                          {"replay/next_obs", &next_obs},
                                                          {"replay/done", &done}}) {
      tensors.push_back({name, m});
    }
  }
  proto::TensorSet set;
  SPIRL_RETURN_IF_ERROR(io::PackTensors(tensors, &set));
  int64_t replay_size = replay_->size(), replay_inserted = replay_->inserted();
  SPIRL_RETURN_IF_ERROR(io::PackCounters(CheckpointCounters(&replay_size, &replay_inserted), &set));
  set.set_model("sac_trainer_checkpoint");
  set.set_version(static_cast<uint64_t>(updates_));
  SPIRL_RETURN_IF_ERROR(io::SaveTensorSet(RunPath("checkpoint.spirlts"), set));
  checkpoint_steps_ = env_steps_;
  spdlog::info("checkpoint at {} env steps ({} updates{}{})", env_steps_, updates_,
               config_.checkpoint_replay() ? ", with replay" : "",
               at_episode_start_ ? "" : ", mid-episode");
  return OkStatus();
}

Status SacTrainer::LoadCheckpoint() {
  const std::string path = RunPath("checkpoint.spirlts");
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet set, io::LoadTensorSet(path));
  int64_t replay_size = 0, replay_inserted = 0;
  std::vector<io::NamedCounter> counters = CheckpointCounters(&replay_size, &replay_inserted);
  // A checkpoint from before named counters: its counter tensors become named counters.
  std::vector<std::string> agent_counter_names;
  for (const io::NamedCounter& c : agent_->CheckpointCounters()) {
    agent_counter_names.push_back(c.name);
  }
  SPIRL_RETURN_IF_ERROR(
      io::UpgradeLegacyCounterColumns(&set, kLegacyCounterTensor, LegacyCounterOrder())
          .WithContext(path));
  SPIRL_RETURN_IF_ERROR(
      io::UpgradeLegacyCounterTensors(&set, agent_counter_names).WithContext(path));
  // The replay tensors' widths depend on the stored replay size: read it first.
  StatusOr<int64_t> stored_replay_size = io::FindCounter(set, kReplaySizeCounter);
  if (!stored_replay_size.ok()) return stored_replay_size.status().WithContext(path);
  replay_size = *stored_replay_size;
  const bool has_replay = io::HasTensor(set, "replay/obs");
  const bool has_mid_episode_flag = io::HasTensor(set, kMidEpisodeTensor);
  const bool has_alpha_peak = io::HasTensor(set, learner::SacAgent::kAlphaPeakTensor);
  if (has_replay != config_.checkpoint_replay()) {
    return FailedPreconditionError(path + (has_replay ? " holds" : " lacks") +
                                   " replay contents but checkpoint_replay is " +
                                   (config_.checkpoint_replay() ? "true" : "false"));
  }
  if (replay_size > replay_->capacity())
    return DataLossError(path + ": replay larger than replay_capacity");
  std::vector<io::NamedTensor> tensors = agent_->CheckpointTensors();
  nn::Matrix window(1, 3);
  tensors.push_back({"trainer/window", &window});
  nn::Matrix mid_episode = nn::Matrix::Zero(1, 1);  // checkpoints before the flag: boundaries
  if (has_mid_episode_flag) tensors.push_back({kMidEpisodeTensor, &mid_episode});
  nn::Matrix alpha_peak(1, 1);  // checkpoints before it: the resumed alpha
  if (has_alpha_peak) tensors.push_back({learner::SacAgent::kAlphaPeakTensor, &alpha_peak});
  const int obs_dim = replay_->obs_dim(), action_dim = replay_->action_dim();
  nn::Matrix obs(obs_dim, replay_size), action(action_dim, replay_size), reward(1, replay_size),
      next_obs(obs_dim, replay_size), done(1, replay_size);
  if (has_replay) {
    for (auto& [name, m] :
         std::vector<std::pair<std::string, nn::Matrix*>>{{"replay/obs", &obs},
                                                          {"replay/action", &action},
                                                          {"replay/reward", &reward},
                                                          {"replay/next_obs", &next_obs},
                                                          {"replay/done", &done}}) {
      tensors.push_back({name, m});
    }
  }
  SPIRL_RETURN_IF_ERROR(io::UnpackTensors(set, tensors).WithContext(path));
  SPIRL_RETURN_IF_ERROR(io::UnpackCounters(set, counters).WithContext(path));
  agent_->RestoreAlphaPeak(has_alpha_peak ? &alpha_peak : nullptr);
  window_ = learner::SacMetrics{
      .critic_loss = window(0, 1), .q = window(0, 0), .divergence = window(0, 2)};
  if (has_replay) {
    replay_->obs_storage().leftCols(replay_size) = obs;
    replay_->action_storage().leftCols(replay_size) = action;
    replay_->reward_storage().leftCols(replay_size) = reward;
    replay_->next_obs_storage().leftCols(replay_size) = next_obs;
    replay_->done_storage().leftCols(replay_size) = done;
    replay_->RestoreCounters(replay_size, replay_inserted);
  }
  if (mid_episode(0, 0) != 0.0f) {
    // The environment's mid-episode state is not stored: start the next episode instead.
    ++episodes_;
    spdlog::warn(
        "{} was taken inside an episode: that episode is abandoned, so the resumed run "
        "is not the uninterrupted one",
        path);
  }
  spdlog::info("resumed from {} at {} env steps, {} updates{}", path, env_steps_, updates_,
               has_replay ? "" : " (replay dropped: warm-up refills it)");
  return OkStatus();
}

StatusOr<envs::EpisodeSummary> SacTrainer::Run(const std::atomic<bool>* stop) {
  SPIRL_ASSIGN_OR_RETURN(
      metrics::MetricsCsv csv,
      updates_ > 0 || env_steps_ > 0
          ? metrics::MetricsCsv::Resume(RunPath("metrics.csv"), Columns(score_name_),
                                        static_cast<double>(env_steps_))
          : metrics::MetricsCsv::Create(RunPath("metrics.csv"), Columns(score_name_)));
  using Clock = std::chrono::steady_clock;
  // Warm-up from the (prior-initialised) policy; its steps are not counted. A resume
  // without the replay refills it the same way. A fresh run with a mixture prior, which the
  // policy cannot copy, warms up with the prior itself and then fits the policy to its mode.
  const int64_t warmup_target = static_cast<int64_t>(
      std::min<uint64_t>(config_.warmup_transitions(), config_.replay_capacity()));
  const bool fresh_mixture = updates_ == 0 && agent_->HasMixturePrior();
  int64_t warmup_done = 0;
  while (replay_->size() < warmup_target) {
    total_steps_ += CollectTransition(fresh_mixture).first;
    ++warmup_done;
  }
  if (warmup_done > 0) {
    spdlog::info("warm-up: {} transitions, {} episodes so far{}", warmup_done, episodes_,
                 fresh_mixture ? " (acting with the mixture prior)" : "");
  }
  if (fresh_mixture && agent_->MixturePriorFitSteps() > 0) {
    nn::Rng fit_rng = root_.Fork("mixture_prior_fit");
    const double loss =
        agent_->FitPolicyToPriorMode(replay_->obs_storage().leftCols(replay_->size()), &fit_rng);
    spdlog::info(
        "policy fitted to the mixture prior's heaviest component: {} steps on {} warm-up "
        "states, final squared error {:.4f}",
        agent_->MixturePriorFitSteps(), replay_->size(), loss);
  }

  const int64_t budget = static_cast<int64_t>(config_.env_steps());
  auto interval_start = Clock::now();
  int64_t interval_steps = 0, interval_updates = 0;
  envs::EpisodeSummary last;
  while (true) {
    if (env_steps_ >= next_eval_ || env_steps_ >= budget) {
      const uint64_t round = static_cast<uint64_t>(eval_round_);
      envs::EpisodeSummary det = Evaluate(true, round), sto = Evaluate(false, round);
      ++eval_round_;
      if (config_.keep_eval_agents()) {
        SPIRL_RETURN_IF_ERROR(
            SaveAgent(RunPath("agents/agent_" + std::to_string(env_steps_) + ".spirlts")));
      }
      const double seconds =
          std::max(1e-9, std::chrono::duration<double>(Clock::now() - interval_start).count());
      const double n = std::max<int64_t>(1, window_updates_);
      std::vector<double> row = {
          static_cast<double>(env_steps_),
          static_cast<double>(updates_),
          det.success_rate,
          det.mean_return,
          sto.success_rate,
          sto.mean_return,
          window_.q / n,
          window_.critic_loss / n,
          window_.divergence / n,
          agent_->alpha(),
          interval_updates / seconds,
          interval_steps / seconds,
          static_cast<double>(window_episodes_),
          window_episodes_ > 0 ? static_cast<double>(window_successes_) / window_episodes_ : NAN};
      if (!score_name_.empty()) {
        row.push_back(det.mean_score);
        row.push_back(sto.mean_score);
        spdlog::info("{} {:.2f} (stochastic {:.2f})", score_name_, det.mean_score, sto.mean_score);
      }
      row.push_back(q_health_.q_min());
      row.push_back(q_health_.q_max());
      row.push_back(q_health_.divergence_std());
      row.push_back(static_cast<double>(q_health_.out_of_bounds_updates()));
      SPIRL_RETURN_IF_ERROR(csv.Append(row));
      spdlog::info(
          "env steps {}/{}  updates {}  success {:.2f} (stochastic {:.2f})  return {:.1f}  q "
          "{:.2f} in [{:.2f}, {:.2f}]  critic {:.4f}  kl {:.3f} (sd {:.3f})  alpha {:.4f}  | "
          "{:.0f} updates/s {:.0f} env steps/s{}",
          env_steps_, budget, updates_, det.success_rate, sto.success_rate, det.mean_return,
          window_.q / n, q_health_.q_min(), q_health_.q_max(), window_.critic_loss / n,
          window_.divergence / n, q_health_.divergence_std(), agent_->alpha(),
          interval_updates / seconds, interval_steps / seconds,
          learner::PriorCacheLogSuffix(*agent_));
      window_ = learner::SacMetrics{};
      q_health_.NewWindow();
      window_updates_ = 0;
      window_episodes_ = window_successes_ = 0;
      interval_start = Clock::now();
      interval_steps = interval_updates = 0;
      last = det;
      next_eval_ += static_cast<int64_t>(config_.eval_every());
      if (env_steps_ >= budget) break;
    }
    if (at_episode_start_ && env_steps_ >= next_checkpoint_) {
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
      next_checkpoint_ += static_cast<int64_t>(config_.checkpoint_every());
    }
    if (stop != nullptr && stop->load()) {
      SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
      SPIRL_RETURN_IF_ERROR(SaveAgent());
      return CancelledError("stopped at " + std::to_string(env_steps_) +
                            " env steps (checkpoint written); --resume continues from there");
    }
    const int steps = CollectTransition().first;
    env_steps_ += steps;
    total_steps_ += steps;
    interval_steps += steps;
    for (uint32_t u = 0; u < config_.updates_per_transition(); ++u) {
      nn::Rng rng = root_.Fork("update").Fork(static_cast<uint64_t>(updates_));
      const int batch_size = static_cast<int>(config_.agent().batch_size());
      replay::TransitionBatch batch =
          config_.n_step_targets() > 1
              ? replay_->SampleNStep(batch_size, static_cast<int>(config_.n_step_targets()),
                                     config_.agent().gamma(), &rng)
              : replay_->Sample(batch_size, &rng);
      learner::SacMetrics m = agent_->Update(batch, &rng, agent_->PolicyUpdates(updates_));
      if (!std::isfinite(m.critic_loss) || !std::isfinite(m.policy_loss)) {
        return InternalError("SAC update " + std::to_string(updates_) +
                             " produced a non-finite loss");
      }
      if (std::optional<std::string> warning = q_health_.Record(*agent_, m, updates_)) {
        spdlog::warn("{}", *warning);
      }
      if (q_health_.exhausted() && config_.stop_on_q_out_of_bounds()) {
        SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
        SPIRL_RETURN_IF_ERROR(SaveAgent());
        return FailedPreconditionError(q_health_.StopMessage() + " (checkpoint and agent written)");
      }
      ++updates_;
      ++interval_updates;
      window_.q += m.q;
      window_.critic_loss += m.critic_loss;
      window_.divergence += m.divergence;
      ++window_updates_;
    }
  }
  // Also inside an episode, so that a run of any length can be extended with --resume.
  if (checkpoint_steps_ != env_steps_) SPIRL_RETURN_IF_ERROR(SaveCheckpoint());
  SPIRL_RETURN_IF_ERROR(SaveAgent());
  return last;
}

}  // namespace spirl::train
