#include "collect/kitchen/kitchen_collector.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <sstream>
#include <vector>

#include "collect/ordered_work_pool.h"
#include "envs/seeding.h"

namespace spirl::collect {
namespace {

constexpr int64_t kMaxChunkEpisodes = 16;   // episodes a worker runs per claim (at most)
constexpr int64_t kLookaheadPerWorker = 3;  // chunks a worker may run ahead of the sink

envs::KitchenEnvOptions EnvOptions(const KitchenCollectOptions& options) {
  envs::KitchenEnvOptions env = options.env;
  env.episode_length = options.max_steps;
  return env;
}

using Chunk = StatusOr<std::vector<KitchenEpisodeResult>>;

Chunk RunChunk(const KitchenCollectOptions& options, int64_t chunk, int64_t size,
               envs::KitchenEnv& env) {
  std::vector<KitchenEpisodeResult> results;
  results.reserve(size);
  for (int64_t k = 0; k < size; ++k)
    results.push_back(RunKitchenEpisode(options, chunk * size + k, env));
  return results;
}

}  // namespace

double KitchenCollectSummary::overall_success_rate() const {
  int64_t attempted = 0, succeeded = 0;
  for (int i = 0; i < envs::kitchen::kNumSubtasks; ++i) {
    attempted += subtasks.attempted[i];
    succeeded += subtasks.succeeded[i];
  }
  return attempted ? double(succeeded) / attempted : 0.0;
}

Status ValidateKitchenCollectOptions(const KitchenCollectOptions& o) {
  if (o.num_episodes <= 0) return InvalidArgumentError("collect: episodes must be positive");
  if (o.num_workers < 1 || o.num_workers > 256)
    return InvalidArgumentError("collect: workers must be in [1, 256]");
  if (o.max_steps <= 0) return InvalidArgumentError("collect: max_steps must be positive");
  if (o.min_subtasks < 1 || o.max_subtasks < o.min_subtasks ||
      o.max_subtasks > envs::kitchen::kNumSubtasks)
    return InvalidArgumentError("collect: need 1 <= min_subtasks <= max_subtasks <= 4");
  if (o.max_target_run < 0 || o.max_target_run > envs::kitchen::kNumSubtasks)
    return InvalidArgumentError("collect: max_target_run must be in [0, 4] (0 = any order)");
  if (!(o.policy.action_noise >= 0.0 && o.policy.action_noise <= 1.0))
    return InvalidArgumentError("collect: action_noise must be in [0, 1]");
  return envs::ValidateKitchenEnvOptions(EnvOptions(o));
}

KitchenEpisodeResult RunKitchenEpisode(const KitchenCollectOptions& options, int64_t index,
                                       envs::KitchenEnv& env) {
  const uint64_t scene_seed = envs::DeriveSeed(options.seed, static_cast<uint64_t>(index));
  const int obs_dim = env.observation_spec().dim;
  std::vector<float> obs(obs_dim);
  env.Reset(scene_seed, obs);
  std::mt19937_64 rng(envs::DeriveSeed(scene_seed, 1));
  KitchenScriptedPolicy policy(
      KitchenScriptedPolicy::RandomPlan(options.min_subtasks, options.max_subtasks, rng,
                                        options.max_target_run),
      options.policy);
  KitchenEpisodeResult out;
  dataset::Episode& episode = out.episode;
  episode.layout_id = scene_seed;
  episode.seed = scene_seed;
  episode.observations.reserve(static_cast<size_t>(options.max_steps) * obs_dim);
  episode.actions.reserve(static_cast<size_t>(options.max_steps) * 4);
  episode.rewards.reserve(options.max_steps);
  for (int t = 0; t < options.max_steps && !policy.finished(); ++t) {
    episode.observations.insert(episode.observations.end(), obs.begin(), obs.end());
    float action[4];
    policy.Act(env, rng, action);
    episode.actions.insert(episode.actions.end(), action, action + 4);
    const envs::StepResult result = env.Step(action, obs);
    episode.rewards.push_back(result.reward);
    if (result.done) break;
  }
  out.physics_failed = env.physics_failed();
  out.complete_plan = policy.finished();
  policy.EndEpisode(env);
  out.subtasks = policy.counts();
  bool all = true;
  for (envs::kitchen::Subtask s : policy.plan())
    all = all && out.subtasks.succeeded[static_cast<int>(s)] > 0;
  episode.success = all && !out.physics_failed;
  return out;
}

dataset::DatasetHeader KitchenDatasetHeader(const KitchenCollectOptions& options) {
  auto env = envs::KitchenEnv::Create(EnvOptions(options));
  SPIRL_CHECK(env.ok(), env.status().ToString());
  dataset::DatasetHeader header;
  header.domain = "kitchen";
  header.obs_dim = (*env)->observation_spec().dim;
  header.action_dim = (*env)->action_spec().dim;
  for (const ObsPart& part : (*env)->observation_spec().parts)
    header.obs_parts.push_back({part.name, part.offset, part.size});
  const envs::KitchenEnvOptions& e = options.env;
  std::ostringstream line;
  line << "spirl collect kitchen seed=" << options.seed << " episodes=" << options.num_episodes
       << " max_steps=" << options.max_steps << " subtasks=" << options.min_subtasks << ".."
       << options.max_subtasks << " max_target_run=" << options.max_target_run
       << " action_noise=" << options.policy.action_noise << " frame_skip=" << e.frame_skip
       << " action_scale=" << e.action_scale << " start_noise=" << e.start_noise
       << " object_noise=" << e.object_noise << " rewards=unordered layout_id=scene_seed";
  header.generator = line.str();
  return header;
}

StatusOr<KitchenCollectSummary> CollectKitchenEpisodes(const KitchenCollectOptions& options,
                                                       const KitchenEpisodeSink& sink,
                                                       const KitchenCollectProgress& progress) {
  SPIRL_RETURN_IF_ERROR(ValidateKitchenCollectOptions(options));
  const auto started = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  // Small collections use small chunks, so that every worker gets some.
  const int64_t chunk_episodes = std::clamp<int64_t>(
      options.num_episodes / (kLookaheadPerWorker * options.num_workers), 1, kMaxChunkEpisodes);
  auto chunks_for = [&](int64_t episodes) {
    return (episodes + chunk_episodes - 1) / chunk_episodes;
  };
  // Chunk k's episodes, run on the workers (each with its own environment), reach the
  // sink in chunk order; only the chunks needed for the missing episodes are claimed.
  auto pool = std::make_unique<OrderedWorkPool<Chunk>>(
      options.num_workers, kLookaheadPerWorker * options.num_workers,
      [&options, chunk_episodes] {
        auto env = std::make_shared<StatusOr<std::unique_ptr<envs::KitchenEnv>>>(
            envs::KitchenEnv::Create(EnvOptions(options)));
        return [&options, chunk_episodes, env](int64_t index) {
          return env->ok() ? RunChunk(options, index, chunk_episodes, *env->value())
                           : Chunk(env->status());
        };
      },
      chunks_for(options.num_episodes));
  KitchenCollectSummary summary;
  Status status;
  while (summary.episodes < options.num_episodes && status.ok()) {
    Chunk chunk = pool->Next();
    if (!chunk.ok()) {
      status = chunk.status();
      break;
    }
    for (const KitchenEpisodeResult& r : *chunk) {
      if (summary.episodes >= options.num_episodes) break;
      if (r.physics_failed) {
        ++summary.physics_failures;
        continue;
      }
      status = sink(r.episode);
      if (!status.ok()) break;
      ++summary.episodes;
      summary.steps += r.episode.length();
      summary.complete_plans += r.complete_plan ? 1 : 0;
      summary.successful_plans += r.episode.success ? 1 : 0;
      for (int i = 0; i < envs::kitchen::kNumSubtasks; ++i) {
        summary.subtasks.attempted[i] += r.subtasks.attempted[i];
        summary.subtasks.succeeded[i] += r.subtasks.succeeded[i];
      }
    }
    // Episodes dropped for physics failures are replaced by further chunks.
    pool->RaiseLimit(pool->next_index() + chunks_for(options.num_episodes - summary.episodes));
    summary.seconds = elapsed();
    if (progress && status.ok()) progress(summary);
  }
  pool.reset();  // stops and joins the workers
  if (!status.ok()) return status;
  summary.seconds = elapsed();
  return summary;
}

}  // namespace spirl::collect
