#include "collect/block_stack/block_stack_collector.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#include "collect/ordered_work_pool.h"
#include "env_spec/block_stack/block_stack_env_config.h"
#include "envs/seeding.h"

namespace spirl::collect {
namespace {

constexpr int64_t kChunkEpisodes = 16;      // episodes a worker runs per claim
constexpr int64_t kLookaheadPerWorker = 3;  // chunks a worker may run ahead of the sink

// The reference's scene: a random base with prestacked_min..max random blocks put onto it
// (centred, resting), and a plan that places `placements` more random blocks on top (with
// nearest_first: the base nearest the gripper, the placed blocks nearest the base).
TowerPlan ContinuedTowerPlan(const BlockStackCollectOptions& options, envs::BlockStackEnv& env,
                             std::mt19937_64& rng) {
  std::vector<int> order = PickPlacePolicy::ShuffledBlocks(env.num_blocks(), rng);
  const int prestacked =
      options.prestacked_min +
      envs::UniformIndex(rng, options.prestacked_max - options.prestacked_min + 1);
  if (options.nearest_first) {
    // Base: nearest the gripper; the prestacked blocks stay the shuffled order's next ones;
    // the placements: the rest, each the nearest the base of those left. Distances within
    // nearest_tie_margin of the nearest count as a tie, which goes to the lowest y.
    const auto take_nearest = [&](std::vector<int>::iterator from, double y0) {
      double nearest = std::numeric_limits<double>::infinity();
      for (auto it = from; it != order.end(); ++it)
        nearest = std::min(nearest, std::abs(env.block(*it).y - y0));
      auto pick = order.end();
      for (auto it = from; it != order.end(); ++it) {
        if (std::abs(env.block(*it).y - y0) > nearest + options.nearest_tie_margin) continue;
        if (pick == order.end() || env.block(*it).y < env.block(*pick).y) pick = it;
      }
      std::rotate(from, pick, pick + 1);
    };
    take_nearest(order.begin(), env.gripper_y());
    const double base_y = env.block(order[0]).y;
    for (auto it = order.begin() + 1 + prestacked; it != order.end(); ++it)
      take_nearest(it, base_y);
  }
  TowerPlan plan;
  plan.blocks.assign(order.begin(), order.begin() + 1 + prestacked + options.placements);
  plan.first = 1 + prestacked;
  const double size = env.tolerances().block_size;
  const envs::BlockCentre base = env.block(plan.blocks[0]);
  for (int k = 1; k <= prestacked; ++k) env.PlaceBlock(plan.blocks[k], base.y, base.z + k * size);
  return plan;
}

using Chunk = StatusOr<std::vector<BlockStackEpisodeResult>>;

Chunk RunChunk(const BlockStackCollectOptions& options, int64_t chunk, envs::BlockStackEnv& env) {
  std::vector<BlockStackEpisodeResult> results;
  results.reserve(kChunkEpisodes);
  for (int64_t k = 0; k < kChunkEpisodes; ++k)
    results.push_back(RunBlockStackEpisode(options, chunk * kChunkEpisodes + k, env));
  return results;
}

}  // namespace

envs::BlockStackEnvOptions BlockStackCollectEnvOptions(const BlockStackCollectOptions& options) {
  envs::BlockStackEnvOptions env = options.env;
  env.episode_length = options.max_steps;
  return env;
}

Status ValidateBlockStackCollectOptions(const BlockStackCollectOptions& o) {
  if (o.num_episodes <= 0) return InvalidArgumentError("collect: episodes must be positive");
  if (o.num_workers < 1 || o.num_workers > 256)
    return InvalidArgumentError("collect: workers must be in [1, 256]");
  if (o.max_steps <= 0) return InvalidArgumentError("collect: max_steps must be positive");
  if (o.min_tower_height < 2 || o.max_tower_height < o.min_tower_height)
    return InvalidArgumentError("collect: need 2 <= min_tower_height <= max_tower_height");
  if (o.env.num_blocks < 2)
    return InvalidArgumentError("collect: num_blocks must be at least 2 (one tower)");
  if (o.placements < 0 || o.prestacked_min < 0 || o.prestacked_max < o.prestacked_min)
    return InvalidArgumentError(
        "collect: need placements >= 0 and 0 <= prestacked_min <= prestacked_max");
  if (o.placements > 0 && 1 + o.prestacked_max + o.placements > o.env.num_blocks) {
    return InvalidArgumentError(
        "collect: a continued tower needs 1 + prestacked_max + placements = " +
        std::to_string(1 + o.prestacked_max + o.placements) + " blocks, the scene has " +
        std::to_string(o.env.num_blocks));
  }
  if (!(o.nearest_tie_margin >= 0.0 && o.nearest_tie_margin <= 1.0))
    return InvalidArgumentError("collect: nearest_tie_margin must be in [0, 1] m");
  if (o.nearest_first && o.placements == 0)
    return InvalidArgumentError(
        "collect: nearest_first chooses a continued tower's blocks; it needs placements > 0");
  if (!(o.policy.action_noise >= 0.0 && o.policy.action_noise <= 1.0))
    return InvalidArgumentError("collect: action_noise must be in [0, 1]");
  if (!(o.policy.via_point_offset >= 0.0 && o.policy.via_point_offset <= 1.0))
    return InvalidArgumentError("collect: via_point_offset must be in [0, 1]");
  return envs::ValidateBlockStackEnvOptions(BlockStackCollectEnvOptions(o));
}

BlockStackEpisodeResult RunBlockStackEpisode(const BlockStackCollectOptions& options, int64_t index,
                                             envs::BlockStackEnv& env) {
  const uint64_t scene_seed = envs::DeriveSeed(options.seed, static_cast<uint64_t>(index));
  const int obs_dim = env.observation_spec().dim;
  std::vector<float> obs(obs_dim);
  env.Reset(scene_seed, obs);
  std::mt19937_64 rng(envs::DeriveSeed(scene_seed, 1));
  std::vector<TowerPlan> plan;
  if (options.placements > 0) {
    plan.push_back(ContinuedTowerPlan(options, env, rng));
    env.WriteObservation(obs);  // the pre-stacked scene
  } else {
    plan = PickPlacePolicy::RandomPlan(env.num_blocks(), options.min_tower_height,
                                       options.max_tower_height, rng);
  }
  PickPlacePolicy policy(std::move(plan), options.policy);
  BlockStackEpisodeResult out;
  dataset::Episode& episode = out.episode;
  episode.layout_id = scene_seed;
  episode.seed = scene_seed;
  episode.observations.reserve(static_cast<size_t>(options.max_steps) * obs_dim);
  episode.actions.reserve(static_cast<size_t>(options.max_steps) * 3);
  episode.rewards.reserve(options.max_steps);
  for (int t = 0; t < options.max_steps && !policy.finished(); ++t) {
    episode.observations.insert(episode.observations.end(), obs.begin(), obs.end());
    float action[3];
    policy.Act(env, rng, action);
    const float* recorded = options.record_clean_actions ? policy.clean_action().data() : action;
    episode.actions.insert(episode.actions.end(), recorded, recorded + 3);
    const envs::StepResult result = env.Step(action, obs);
    episode.rewards.push_back(result.reward);
    if (result.done) break;
  }
  out.physics_failed = env.physics_failed();
  out.complete_plan = policy.finished();
  out.towers_attempted = policy.towers_attempted();
  out.towers_built = policy.towers_built();
  out.towers_failed = policy.towers_failed();
  out.placements = policy.placements_done();
  episode.success =
      out.complete_plan && out.towers_built == out.towers_attempted && out.towers_built > 0;
  return out;
}

dataset::DatasetHeader BlockStackDatasetHeader(const BlockStackCollectOptions& options) {
  auto env = envs::BlockStackEnv::Create(BlockStackCollectEnvOptions(options));
  SPIRL_CHECK(env.ok(), env.status().ToString());
  dataset::DatasetHeader header;
  header.domain = "block_stack";
  header.obs_dim = (*env)->observation_spec().dim;
  header.action_dim = (*env)->action_spec().dim;
  for (const ObsPart& part : (*env)->observation_spec().parts)
    header.obs_parts.push_back({part.name, part.offset, part.size});
  const envs::BlockStackEnvOptions& e = options.env;
  std::ostringstream line;
  line << "spirl collect block_stack num_blocks=" << e.num_blocks << " seed=" << options.seed
       << " episodes=" << options.num_episodes << " max_steps=" << options.max_steps
       << " tower_height=" << options.min_tower_height << ".." << options.max_tower_height
       << (options.placements > 0
               ? " continued_tower prestacked=" + std::to_string(options.prestacked_min) + ".." +
                     std::to_string(options.prestacked_max) +
                     " placements=" + std::to_string(options.placements)
               : std::string())
       << " action_noise=" << options.policy.action_noise
       << (options.record_clean_actions ? " record_clean_actions" : "")
       << (options.policy.via_point_offset > 0.0
               ? " via_point_offset=" + std::to_string(options.policy.via_point_offset)
               : std::string())
       << " frame_skip=" << e.frame_skip << " action_scale=" << e.action_scale
       << " placement_half_width=" << e.placement_half_width << " min_block_gap=" << e.min_block_gap
       << " layout_id=scene_seed";
  header.generator = line.str();
  return header;
}

StatusOr<BlockStackCollectSummary> CollectBlockStackEpisodes(
    const BlockStackCollectOptions& options, const BlockStackEpisodeSink& sink,
    const BlockStackCollectProgress& progress) {
  SPIRL_RETURN_IF_ERROR(ValidateBlockStackCollectOptions(options));
  const auto started = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  // Chunk k's episodes, run on the workers (each with its own environment), reach the
  // sink in chunk order.
  auto pool = std::make_unique<OrderedWorkPool<Chunk>>(
      options.num_workers, kLookaheadPerWorker * options.num_workers, [&options] {
        auto env = std::make_shared<StatusOr<std::unique_ptr<envs::BlockStackEnv>>>(
            envs::BlockStackEnv::Create(BlockStackCollectEnvOptions(options)));
        return [&options, env](int64_t index) {
          return env->ok() ? RunChunk(options, index, *env->value()) : Chunk(env->status());
        };
      });
  BlockStackCollectSummary summary;
  Status status;
  while (summary.episodes < options.num_episodes && status.ok()) {
    Chunk chunk = pool->Next();
    if (!chunk.ok()) {
      status = chunk.status();
      break;
    }
    for (const BlockStackEpisodeResult& r : *chunk) {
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
      summary.towers_attempted += r.towers_attempted;
      summary.towers_built += r.towers_built;
      summary.towers_failed += r.towers_failed;
      summary.placements += r.placements;
    }
    summary.seconds = elapsed();
    if (progress && status.ok()) progress(summary);
  }
  pool.reset();  // stops and joins the workers
  if (!status.ok()) return status;
  summary.seconds = elapsed();
  return summary;
}

}  // namespace spirl::collect
