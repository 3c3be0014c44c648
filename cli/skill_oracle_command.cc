// `spirl skill-oracle [SKILL_MODEL]`: the ceiling of block stacking's skill space. Builds one
// tower with the scripted pick-and-place policy (its own actions, with the data's noise),
// then, given a skill model, with perfect skill choices: every H steps the policy's next H
// noise-free actions, planned on a copy of the scene, are encoded (posterior mean) and the
// decoder executes that skill (collect/block_stack/skill_oracle.h). Also reports how likely
// the prior finds those skills at the states where they are chosen. Prints each way's
// stacked blocks at the end of the episode as mean +- standard error, then one JSON line.

#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "collect/block_stack/skill_oracle.h"
#include "common/logging/logging.h"
#include "common/model/skill_model_io.h"
#include "envs/block_stack/block_stack_env.h"
#include "envs/seeding.h"
#include "train/policy_evaluation.h"

namespace spirl::cli {
namespace {

struct SkillOracleFlags {
  std::string skill_model;  // empty: the scripted policy only
  int episodes = 20;
  int tower = 6;  // blocks in the planned tower, its base included
  int blocks = 11;
  std::string placement = "row";
  double half_width = 0.6;
  int episode_length = 1000;
  double noise = 0.1;
  uint64_t seed = 0;
};

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "spirl skill-oracle: %s\n", message.c_str());
  return code;
}

// One figure's values over episodes.
struct Figure {
  std::vector<double> values;
  double mean() const { return train::MeanAndStderr(values).first; }
  double stderr_of_mean() const { return train::MeanAndStderr(values).second; }
};

struct Way {
  explicit Way(const char* way_name) : name(way_name) {}
  const char* name;
  Figure stacked, returns, placements, finished, nll_oracle, nll_sampled, component_is_mode,
      component_weight;
};

int RunSkillOracle(const SkillOracleFlags& flags) {
  if (flags.episodes < 1) return Fail(kExitUsage, "--episodes must be >= 1");
  if (flags.tower < 2 || flags.tower > flags.blocks)
    return Fail(kExitUsage, "--tower must be in [2, --blocks]");
  if (!(flags.noise >= 0.0 && flags.noise <= 1.0))
    return Fail(kExitUsage, "--noise must be in [0, 1]");
  if (Status s = logging::InitLogging("warn", "skill-oracle"); !s.ok())
    return Fail(kExitUsage, s.ToString());
  envs::BlockStackEnvOptions options;
  options.num_blocks = flags.blocks;
  options.episode_length = flags.episode_length;
  options.placement =
      flags.placement == "row" ? envs::BlockPlacement::kRow : envs::BlockPlacement::kRandom;
  options.placement_half_width = flags.half_width;
  std::unique_ptr<model::LoadedSkillModel> loaded;
  if (!flags.skill_model.empty()) {
    auto model = model::LoadSkillModel(flags.skill_model);
    if (!model.ok()) return Fail(kExitFailure, model.status().ToString());
    loaded = std::make_unique<model::LoadedSkillModel>(std::move(model).value());
    if (loaded->model->decoder().closed_loop())
      return Fail(kExitUsage,
                  "the oracle encodes action chunks alone: open-loop skill models only");
    // The model's prior reads the nearby_blocks / local_view / tower_top parts it was trained
    // with.
    for (const auto& part : loaded->model->config().prior_obs_parts()) {
      if (part == "local_view") options.local_view_cells = 16;
      if (part == "tower_top") options.tower_top = true;
    }
  }
  auto env = envs::BlockStackEnv::Create(options);
  if (!env.ok()) return Fail(kExitUsage, env.status().ToString());
  auto lookahead = envs::BlockStackEnv::Create(options, (*env)->shared_model());
  if (!lookahead.ok()) return Fail(kExitFailure, lookahead.status().ToString());
  std::unique_ptr<model::SkillExecutor> executor;
  if (loaded) {
    auto made = model::SkillExecutor::Create(loaded->model.get(), (*env)->observation_spec());
    if (!made.ok()) return Fail(kExitUsage, made.status().ToString());
    executor = std::make_unique<model::SkillExecutor>(std::move(made).value());
  }
  collect::PickPlaceOptions planner;
  planner.action_noise = flags.noise;
  std::vector<Way> ways = {Way("scripted")};
  if (loaded) ways.emplace_back("oracle");
  // With a mixture prior: perfect choices among the prior's own components.
  const bool mixture = loaded && loaded->model->config().prior() == proto::SkillModelConfig::GMM;
  if (mixture) ways.emplace_back("component");
  std::vector<float> obs((*env)->observation_spec().dim);
  for (int e = 0; e < flags.episodes; ++e) {
    const uint64_t seed = envs::DeriveSeed(flags.seed, static_cast<uint64_t>(e));
    for (Way& way : ways) {
      const bool component = std::string(way.name) == "component";
      const bool oracle = component || std::string(way.name) == "oracle";
      (*env)->Reset(seed, obs);
      const collect::SkillOracleEpisode result = collect::RunSkillOracleEpisode(
          **env, **lookahead, {collect::NearestFirstTowerPlan(**env, flags.tower)}, planner,
          envs::DeriveSeed(seed, 1), oracle ? loaded->model.get() : nullptr,
          oracle ? executor.get() : nullptr,
          component ? collect::OracleSkill::kNearestPriorComponent
                    : collect::OracleSkill::kPosterior);
      way.stacked.values.push_back(result.stacked_blocks);
      way.returns.values.push_back(result.episode_return);
      way.placements.values.push_back(result.placements);
      way.finished.values.push_back(result.plan_finished ? 1.0 : 0.0);
      if (oracle) {
        way.nll_oracle.values.push_back(result.prior_nll_oracle);
        way.nll_sampled.values.push_back(result.prior_nll_sampled);
      }
      if (component) {
        way.component_is_mode.values.push_back(result.component_is_mode);
        way.component_weight.values.push_back(result.component_weight);
      }
    }
  }
  std::ostringstream json;
  json << "{\"skill_model\":\"" << flags.skill_model << "\",\"blocks\":" << flags.blocks
       << ",\"placement\":\"" << flags.placement << "\",\"tower\":" << flags.tower
       << ",\"episodes\":" << flags.episodes << ",\"noise\":" << flags.noise;
  for (const Way& way : ways) {
    std::fprintf(stderr,
                 "skill-oracle: %-8s stacked blocks %.3f +- %.3f, return %.0f +- %.0f, placements "
                 "%.2f of %d, plan finished in %.0f%% of %d episodes\n",
                 way.name, way.stacked.mean(), way.stacked.stderr_of_mean(), way.returns.mean(),
                 way.returns.stderr_of_mean(), way.placements.mean(), flags.tower - 1,
                 100.0 * way.finished.mean(), flags.episodes);
    json << ",\"" << way.name << "\":{\"stacked_blocks\":" << way.stacked.mean()
         << ",\"stacked_blocks_stderr\":" << way.stacked.stderr_of_mean()
         << ",\"return\":" << way.returns.mean() << ",\"placements\":" << way.placements.mean()
         << ",\"plan_finished\":" << way.finished.mean();
    if (!way.nll_oracle.values.empty()) {
      std::fprintf(stderr,
                   "skill-oracle: the prior's -log p(z | s), per skill: the oracle's z %.2f, "
                   "a z sampled from the prior %.2f (nats)\n",
                   way.nll_oracle.mean(), way.nll_sampled.mean());
      json << ",\"prior_nll_oracle\":" << way.nll_oracle.mean()
           << ",\"prior_nll_sampled\":" << way.nll_sampled.mean();
    }
    if (!way.component_is_mode.values.empty()) {
      std::fprintf(stderr,
                   "skill-oracle: the nearest component is the prior's heaviest at %.0f%% of the "
                   "skills; its weight %.2f on average\n",
                   100.0 * way.component_is_mode.mean(), way.component_weight.mean());
      json << ",\"component_is_mode\":" << way.component_is_mode.mean()
           << ",\"component_weight\":" << way.component_weight.mean();
    }
    json << "}";
  }
  json << "}";
  std::printf("%s\n", json.str().c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    skill_oracle, "skill-oracle",
    "Block stacking's ceiling: the scripted tower builder, and the skills it would choose", 24,
    [](CLI::App* app) {
      auto flags = std::make_shared<SkillOracleFlags>();
      app->add_option("skill_model", flags->skill_model,
                      "A `spirl pretrain` run directory of an open-loop skill model (optional: "
                      "without it only the scripted policy runs)")
          ->check(CLI::ExistingDirectory);
      app->add_option("--episodes", flags->episodes, "Episodes per way (20)");
      app->add_option("--tower", flags->tower,
                      "Blocks in the planned tower, its base included (6: 5 placements)");
      app->add_option("--blocks", flags->blocks, "Blocks in the scene (11, the task's)");
      app->add_option("--placement", flags->placement,
                      "row (the task's: evenly spaced, a fixed start) or random")
          ->check(CLI::IsMember({"row", "random"}));
      app->add_option("--half-width", flags->half_width,
                      "--placement random's half width in metres (0.6; the data's: 0.3)");
      app->add_option("--episode-length", flags->episode_length, "Steps per episode (1000)");
      app->add_option("--noise", flags->noise,
                      "The scripted way's action noise std (0.1, the data's); the oracle "
                      "plans noise-free");
      app->add_option("--seed", flags->seed, "Scene seeds derive from it (0)");
      app->footer(
          "The tower's base is the block nearest y = 0 and the others follow nearest to it\n"
          "first. The scripted way executes the policy's own actions (with --noise); the oracle\n"
          "way (with SKILL_MODEL) plans the policy's next H noise-free actions on a copy of the\n"
          "scene every H steps, encodes them to the posterior mean skill and executes its\n"
          "decoding, unsquashed. With a mixture prior the component way executes instead the\n"
          "mean of the prior's component whose decoding is nearest the planned actions: perfect\n"
          "choices among the prior's own components. Stacked blocks are the environment's\n"
          "metric (grasp-gated, at the end of the episode). The prior line compares\n"
          "-log p(z | s) of the oracle's skills with that of the prior's own samples at the\n"
          "same states.");
      return [flags] { return RunSkillOracle(*flags); };
    });

}  // namespace spirl::cli
