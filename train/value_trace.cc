#include "train/value_trace.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>

#include "common/config/train_config.h"
#include "common/io/tensor_io.h"
#include "common/model/skill_executor.h"
#include "common/nn/random.h"
#include "envs/env_factory.h"
#include "envs/episode_runner.h"
#include "learner/sac/agent_factory.h"
#include "train/policy_evaluation.h"
#include "train/run_task_config.h"

namespace spirl::train {
// The tensors of `file` that `agent` checkpoints (a checkpoint also holds the trainer's and
// the replay's), unpacked into it.
Status LoadAgentWithCritics(const std::string& path, learner::SacAgent* agent) {
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet file, io::LoadTensorSet(path));
  const std::vector<io::NamedTensor> expected = agent->CheckpointTensors();
  return io::UnpackTensors(io::TensorsNamedIn(file, expected), expected)
      .WithContext(path +
                   " (the critics are needed: an agent file or checkpoint of "
                   "`spirl train`, not an exported policy)");
}

StatusOr<std::unique_ptr<RunWithCritics>> LoadRunWithCritics(const std::string& run_dir,
                                                             const std::string& agent_path) {
  auto run = std::make_unique<RunWithCritics>();
  SPIRL_ASSIGN_OR_RETURN(run->config, LoadValidatedTrainConfig(RunConfigPath(run_dir), run_dir));
  SPIRL_ASSIGN_OR_RETURN(run->env, envs::MakeEnv(run->config));
  const ObsSpec& spec = run->env->observation_spec();
  SPIRL_ASSIGN_OR_RETURN(run->models, learner::LoadPretrainedModels(run->config));
  SPIRL_ASSIGN_OR_RETURN(run->agent, learner::CreateSacAgent(run->config, run->models, spec,
                                                             run->env->action_spec().dim));
  SPIRL_RETURN_IF_ERROR(LoadAgentWithCritics(
      agent_path.empty() ? run_dir + "/agent.spirlts" : agent_path, run->agent.get()));
  if (run->models.skill.model != nullptr && config::IsSkillMethod(run->config.agent().method())) {
    SPIRL_ASSIGN_OR_RETURN(model::SkillExecutor e,
                           model::SkillExecutor::Create(run->models.skill.model.get(), spec));
    run->executor = std::make_unique<model::SkillExecutor>(std::move(e));
  }
  return run;
}

void ComputeReturns(std::span<TracedDecision> episode, double gamma, double alpha) {
  double discounted = 0, soft = 0, next_divergence = 0;
  for (size_t k = episode.size(); k-- > 0;) {
    TracedDecision& d = episode[k];
    const bool terminal = d.done || k + 1 == episode.size();
    discounted = d.reward + (terminal ? 0.0 : gamma * discounted);
    soft = d.reward + (terminal ? 0.0 : gamma * (soft - alpha * next_divergence));
    d.discounted_return = discounted;
    d.soft_return = soft;
    next_divergence = d.divergence;
  }
}

StatusOr<std::vector<TracedDecision>> TraceValues(const std::string& run_dir,
                                                  const std::string& agent_path,
                                                  const ValueTraceOptions& options) {
  if (options.episodes < 1) return InvalidArgumentError("value trace: episodes must be >= 1");
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<RunWithCritics> run,
                         LoadRunWithCritics(run_dir, agent_path));
  const proto::TrainConfig& config = run->config;
  const ObsSpec& spec = run->env->observation_spec();
  learner::SacAgent* agent = run->agent.get();
  learner::SacAgent* judge = agent;
  std::unique_ptr<learner::SacAgent> critic_agent;
  if (!options.critic_agent_path.empty()) {
    SPIRL_ASSIGN_OR_RETURN(critic_agent, learner::CreateSacAgent(config, run->models, spec,
                                                                 run->env->action_spec().dim));
    SPIRL_RETURN_IF_ERROR(LoadAgentWithCritics(options.critic_agent_path, critic_agent.get()));
    judge = critic_agent.get();
  }
  envs::EpisodeRunner runner(run->env.get(), run->executor.get());
  const ObsPart* position = spec.Find("position");
  // Q and alpha in the task's reward units (agent.reward_scale scales both).
  const double gamma = config.agent().gamma(), units = judge->reward_scale();
  const double alpha = judge->alpha() / units;
  std::vector<TracedDecision> trace;
  for (int e = 0; e < options.episodes; ++e) {
    const uint64_t seed = EvaluationEpisodeSeed(options.seed, e, options.stochastic);
    nn::Rng act_rng(seed), divergence_rng(nn::MixSeed(seed + 1));
    runner.Reset(seed);
    const size_t first = trace.size();
    while (!runner.done()) {
      TracedDecision d;
      d.episode = e;
      d.step = runner.episode().length;
      const std::vector<float> obs(runner.obs().begin(), runner.obs().end());
      if (position != nullptr) {
        d.position.assign(obs.begin() + position->offset,
                          obs.begin() + position->offset + position->size);
      }
      const envs::Decision step = runner.Step(
          [&](std::span<const float> o) { return agent->Act(o, &act_rng, !options.stochastic); });
      const nn::Matrix s = Eigen::Map<const nn::Matrix>(obs.data(), spec.dim, 1);
      const nn::Matrix a = Eigen::Map<const nn::Matrix>(step.action.data(), step.action.size(), 1);
      const nn::Matrix q = judge->CriticValues(s, a);
      d.q0 = q(0, 0) / units;
      d.q1 = q(1, 0) / units;
      d.q_min = q.col(0).minCoeff() / units;
      d.divergence = judge->Divergence(s, &divergence_rng)(0, 0);
      d.reward = step.reward;
      d.done = step.done;
      trace.push_back(std::move(d));
    }
    ComputeReturns(std::span<TracedDecision>(trace).subspan(first), gamma, alpha);
  }
  return trace;
}

Status WriteValueTraceCsv(const std::string& path, std::span<const TracedDecision> trace) {
  std::ofstream out(path);
  if (!out) return InternalError("cannot write " + path);
  const size_t position_size = trace.empty() ? 0 : trace.front().position.size();
  out << "episode,step";
  for (size_t i = 0; i < position_size; ++i) out << ",position_" << i;
  out << ",q0,q1,q_min,divergence,reward,done,discounted_return,soft_return\n";
  char buffer[64];
  auto number = [&](double v) {
    std::snprintf(buffer, sizeof(buffer), "%.6g", v);
    return buffer;
  };
  for (const TracedDecision& d : trace) {
    out << d.episode << ',' << d.step;
    for (float p : d.position) out << ',' << number(p);
    out << ',' << number(d.q0) << ',' << number(d.q1) << ',' << number(d.q_min) << ','
        << number(d.divergence) << ',' << number(d.reward) << ',' << (d.done ? 1 : 0) << ','
        << number(d.discounted_return) << ',' << number(d.soft_return) << '\n';
  }
  out.close();
  if (!out) return InternalError("error writing " + path);
  return OkStatus();
}

}  // namespace spirl::train
