#include "actor/service/evaluator.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "actor/service/policy_snapshot.h"
#include "common/io/atomic_file.h"
#include "common/net/socket_security.h"
#include "envs/env_factory.h"

namespace spirl::actor {
namespace {

std::vector<std::string> Columns(const std::string& score_name) {
  std::vector<std::string> columns = {
      "env_steps",         "updates",        "success_rate", "return", "success_rate_stochastic",
      "return_stochastic", "policy_version", "wall_s"};
  if (!score_name.empty()) {
    columns.push_back(score_name);
    columns.push_back(score_name + "_stochastic");
  }
  return columns;
}

std::string RowJson(const EvalRow& r, const std::string& score_name) {
  char buffer[640];
  std::snprintf(
      buffer, sizeof(buffer),
      "{\"env_steps\": %llu, \"updates\": %llu, \"policy_version\": %llu, \"success_rate\": %.6g, "
      "\"return\": %.6g, \"success_rate_stochastic\": %.6g, \"return_stochastic\": %.6g, "
      "\"wall_s\": %.3f}",
      static_cast<unsigned long long>(r.env_steps), static_cast<unsigned long long>(r.updates),
      static_cast<unsigned long long>(r.policy_version), r.deterministic.success_rate,
      r.deterministic.mean_return, r.stochastic.success_rate, r.stochastic.mean_return, r.wall_s);
  std::string json = buffer;
  if (!score_name.empty()) {
    std::snprintf(buffer, sizeof(buffer), ", \"%s\": %.6g, \"%s_stochastic\": %.6g}",
                  score_name.c_str(), r.deterministic.mean_score, score_name.c_str(),
                  r.stochastic.mean_score);
    json.pop_back();  // the closing brace
    json += buffer;
  }
  return json;
}

}  // namespace

StatusOr<std::unique_ptr<Evaluator>> Evaluator::Create(EvaluatorOptions options) {
  auto e = std::unique_ptr<Evaluator>(new Evaluator(std::move(options)));
  const proto::ServiceConfig& config = e->options_.config;
  SPIRL_ASSIGN_OR_RETURN(e->env_, envs::MakeEnv(config.train()));
  SPIRL_ASSIGN_OR_RETURN(e->score_name_, envs::EpisodeScoreName(config.train()));
  SPIRL_ASSIGN_OR_RETURN(e->models_,
                         model::BuildActorModels(config.train(), e->env_->observation_spec(),
                                                 e->env_->action_spec().dim));
  if (e->models_.skill.model) {
    SPIRL_ASSIGN_OR_RETURN(
        model::SkillExecutor executor,
        model::SkillExecutor::Create(e->models_.skill.model.get(), e->env_->observation_spec()));
    e->executor_ = std::make_unique<model::SkillExecutor>(std::move(executor));
  }
  e->runner_.emplace(e->env_.get(), e->executor_.get());
  const std::string& run_dir = config.train().run().run_dir();
  std::error_code ec;
  std::filesystem::create_directories(run_dir, ec);
  if (ec) return InternalError("cannot create run directory " + run_dir + ": " + ec.message());
  const std::string csv_path = e->RunPath(kMetricsFile);
  if (std::filesystem::exists(csv_path)) {
    SPIRL_ASSIGN_OR_RETURN(metrics::MetricsCsv csv,
                           metrics::MetricsCsv::Resume(csv_path, Columns(e->score_name_),
                                                       std::numeric_limits<double>::infinity()));
    e->csv_.emplace(std::move(csv));
  } else {
    SPIRL_ASSIGN_OR_RETURN(metrics::MetricsCsv csv,
                           metrics::MetricsCsv::Create(csv_path, Columns(e->score_name_)));
    e->csv_.emplace(std::move(csv));
  }
  net::SocketOptions curve;
  SPIRL_RETURN_IF_ERROR(
      net::ApplyClientSecurity(config.security(), &curve).WithContext("security.client_key"));
  SPIRL_ASSIGN_OR_RETURN(e->params_, ParameterClient::Create(ParameterClientOptions{
                                         .params = config.actor().params(),
                                         .snapshot = config.actor().snapshot(),
                                         .context = e->options_.context,
                                         .curve = curve}));
  e->start_ = std::chrono::steady_clock::now();
  return e;
}

envs::EpisodeSummary Evaluator::Evaluate(bool deterministic, uint64_t round) {
  std::vector<envs::EpisodeResult> episodes;
  for (int e = 0; e < static_cast<int>(options_.config.actor().eval_episodes()); ++e) {
    const uint64_t seed = envs::EvaluationSeed(round, e, !deterministic);
    nn::Rng rng(seed);
    episodes.push_back(runner_->Run(seed, [&](std::span<const float> obs) {
      return models_.policy->Act(obs, &rng, deterministic);
    }));
  }
  return envs::SummarizeEpisodes(episodes);
}

Status Evaluator::WriteSummary(const EvalRow& row) {
  if (!best_ || row.deterministic.success_rate > best_->deterministic.success_rate) best_ = row;
  const std::string json =
      "{\n  \"evaluations\": " + std::to_string(round_) +
      ",\n  \"latest\": " + RowJson(row, score_name_) +
      ",\n  \"best\": " + RowJson(*best_, score_name_) +
      ",\n  \"best_success_rate\": " + std::to_string(best_->deterministic.success_rate) +
      ",\n  \"latest_success_rate\": " + std::to_string(row.deterministic.success_rate) + "\n}\n";
  return io::WriteFileAtomically(RunPath(kSummaryFile), json);
}

StatusOr<std::optional<EvalRow>> Evaluator::Consider(const proto::ParameterSnapshot& snapshot) {
  const uint64_t every = options_.config.actor().eval_every_updates();
  if (last_evaluated_updates_ && snapshot.updates() < *last_evaluated_updates_ + every)
    return std::optional<EvalRow>();
  if (Status s = LoadPolicySnapshot(snapshot, models_.policy.get()); !s.ok()) {
    spdlog::error("evaluator: rejected a snapshot: {}", s.ToString());
    return std::optional<EvalRow>();
  }
  EvalRow row;
  row.env_steps = snapshot.env_steps();
  row.updates = snapshot.updates();
  row.policy_version = snapshot.version();
  row.deterministic = Evaluate(true, round_);
  row.stochastic = Evaluate(false, round_);
  ++round_;
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  last_evaluated_updates_ = snapshot.updates();
  std::vector<double> values = {static_cast<double>(row.env_steps),
                                static_cast<double>(row.updates),
                                row.deterministic.success_rate,
                                row.deterministic.mean_return,
                                row.stochastic.success_rate,
                                row.stochastic.mean_return,
                                static_cast<double>(row.policy_version),
                                row.wall_s};
  if (!score_name_.empty()) {
    values.push_back(row.deterministic.mean_score);
    values.push_back(row.stochastic.mean_score);
  }
  SPIRL_RETURN_IF_ERROR(csv_->Append(values));
  SPIRL_RETURN_IF_ERROR(WriteSummary(row));
  spdlog::info(
      "evaluator: version {} ({} updates, {} env steps): success {:.2f} (stochastic {:.2f}) return "
      "{:.1f}",
      row.policy_version, row.updates, row.env_steps, row.deterministic.success_rate,
      row.stochastic.success_rate, row.deterministic.mean_return);
  return std::optional<EvalRow>(row);
}

Status Evaluator::Run(const std::atomic<bool>& stop) {
  auto last_log = std::chrono::steady_clock::now();
  while (!stop.load() && (options_.max_evaluations == 0 || round_ < options_.max_evaluations)) {
    std::optional<proto::ParameterSnapshot> snapshot =
        params_->Poll(std::chrono::milliseconds(200));
    if (!snapshot) {
      if (round_ == 0 && std::chrono::steady_clock::now() - last_log > std::chrono::seconds(5)) {
        spdlog::info("evaluator: waiting for the learner's first snapshot from {}",
                     options_.config.actor().snapshot());
        last_log = std::chrono::steady_clock::now();
      }
      continue;
    }
    SPIRL_RETURN_IF_ERROR(Consider(*snapshot).status());
  }
  return OkStatus();
}

}  // namespace spirl::actor
