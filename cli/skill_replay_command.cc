// `spirl skill-replay DATASET SKILL_MODEL`: how much of the block-stacking data the skill
// space itself can reproduce, with no prior and no RL. Each dataset episode is restarted from
// its first recorded state (gripper and block positions) and played three ways: its recorded
// actions (what the data did, up to the restart's small differences), its H-step chunks
// encoded to the posterior mean and decoded (the skills' reconstruction, run in closed
// physics), and the prior's mode z every H steps (unsquashed, the latent the decoder was
// trained on; `spirl evaluate --prior` executes skill_scale * tanh of it, as the policy does).
// Prints each way's stacked blocks at the end of the episode as mean +- standard error, then
// one JSON line.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli/command_registry.h"
#include "common/config/config_errors.h"
#include "common/config/train_config.h"
#include "common/dataset/dataset_reader.h"
#include "common/logging/logging.h"
#include "common/model/policy_net.h"
#include "common/model/skill_executor.h"
#include "common/model/skill_model_io.h"
#include "envs/block_stack/block_stack_env.h"
#include "train/policy_evaluation.h"

namespace spirl::cli {
namespace {

struct SkillReplayFlags {
  std::string dataset;
  std::string skill_model;
  int episodes = 20;
  std::string chunks_csv;  // per-chunk choice errors, when set
  // none: z; tanh: scale tanh(z); scaled-tanh: scale tanh(z / scale); box: SquashBox(z)
  std::string squash = "none";
  float skill_scale = 2.0f;
  std::vector<float> skill_low, skill_high;  // box's, one per latent dimension
};

// Mean and standard error of per-chunk errors.
class ChunkErrors {
 public:
  void Add(double e) {
    last_ = e;
    sum_ += e;
    sum_sq_ += e * e;
    ++count_;
  }
  size_t count() const { return count_; }
  double last() const { return last_; }
  double mean() const { return count_ ? sum_ / count_ : 0.0; }
  double stderr_of_mean() const {
    if (count_ < 2) return 0.0;
    const double var = (sum_sq_ - sum_ * sum_ / count_) / (count_ - 1);
    return std::sqrt(std::max(var, 0.0) / count_);
  }

 private:
  double sum_ = 0.0, sum_sq_ = 0.0, last_ = 0.0;
  size_t count_ = 0;
};

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "spirl skill-replay: %s\n", message.c_str());
  return code;
}

int RunSkillReplay(const SkillReplayFlags& flags) {
  if (flags.episodes < 1) return Fail(kExitUsage, "--episodes must be >= 1");
  if (!(flags.skill_scale > 0.0f)) return Fail(kExitUsage, "--skill-scale must be > 0");
  if (Status s = logging::InitLogging("warn", "skill-replay"); !s.ok())
    return Fail(kExitUsage, s.ToString());
  auto reader = dataset::DatasetReader::Open(flags.dataset);
  if (!reader.ok()) return Fail(kExitFailure, reader.status().ToString());
  const dataset::DatasetHeader& header = (*reader)->header();
  if (header.domain != "block_stack") {
    return Fail(kExitUsage, flags.dataset + " is a '" + header.domain +
                                "' dataset; skill-replay restarts block-stacking episodes only");
  }
  auto loaded = model::LoadSkillModel(flags.skill_model);
  if (!loaded.ok()) return Fail(kExitFailure, loaded.status().ToString());
  model::SkillModel& skills = *loaded->model;
  if (skills.decoder().closed_loop())
    return Fail(kExitUsage,
                "skill-replay encodes action chunks alone: open-loop skill models only");

  // The data's environment, from the observation layout the dataset records.
  envs::BlockStackEnvOptions options;
  options.placement = envs::BlockPlacement::kRandom;
  int blocks_offset = -1, gripper_offset = -1, velocity_offset = -1, finger_offset = -1;
  for (const dataset::ObsPart& part : header.obs_parts) {
    if (part.name == "blocks") {
      options.num_blocks = part.size / 3;
      blocks_offset = part.offset;
    }
    if (part.name == "nearby_blocks") options.nearby_blocks = part.size / 2;
    if (part.name == "gripper_position") gripper_offset = part.offset;
    if (part.name == "gripper_velocity") velocity_offset = part.offset;
    if (part.name == "finger_opening") finger_offset = part.offset;
    if (part.name == "local_view")
      options.local_view_cells = static_cast<int>(std::lround(std::sqrt(part.size)));
    if (part.name == "tower_top") options.tower_top = true;
  }
  if (blocks_offset < 0) return Fail(kExitUsage, flags.dataset + " has no \"blocks\" part");
  if (gripper_offset < 0 || velocity_offset < 0 || finger_offset < 0)
    return Fail(kExitUsage, flags.dataset + " does not have the block-stacking layout");
  const int horizon = static_cast<int>(skills.config().horizon());
  const int nz = static_cast<int>(skills.config().latent_dim());
  const bool box = flags.squash == "box";
  if (box != !flags.skill_low.empty() || flags.skill_low.size() != flags.skill_high.size() ||
      (box && static_cast<int>(flags.skill_low.size()) != nz)) {
    return Fail(kExitUsage, "--squash box takes --skill-low and --skill-high, " +
                                std::to_string(nz) +
                                " values each (`spirl skill-range` prints "
                                "them), and only it does");
  }
  if (box) {
    config::ConfigErrors errors;
    config::CheckSkillBox(flags.skill_low, flags.skill_high, errors);
    if (!errors.ok())
      return Fail(kExitUsage, "--skill-low / --skill-high: " + errors.ToStatus().ToString());
  }
  const nn::Vector box_low = Eigen::Map<const nn::Vector>(
      flags.skill_low.data(), static_cast<Eigen::Index>(flags.skill_low.size()));
  const nn::Vector box_high = Eigen::Map<const nn::Vector>(
      flags.skill_high.data(), static_cast<Eigen::Index>(flags.skill_high.size()));

  // Long enough that no replay is cut short: each plays at most the episode's own length.
  options.episode_length = 1 << 20;
  auto env = envs::BlockStackEnv::Create(options);
  if (!env.ok()) return Fail(kExitFailure, env.status().ToString());
  std::vector<float> obs((*env)->observation_spec().dim);
  if (static_cast<int>(obs.size()) != header.obs_dim) {
    return Fail(kExitUsage, "the dataset's observation has " + std::to_string(header.obs_dim) +
                                " floats, its environment " + std::to_string(obs.size()));
  }
  auto executor = model::SkillExecutor::Create(&skills, (*env)->observation_spec());
  if (!executor.ok()) return Fail(kExitUsage, executor.status().ToString());

  // The latent a skill is executed with, as a policy whose mean u is z executes it.
  auto executed = [&](const nn::Vector& z) -> nn::Vector {
    if (flags.squash == "none") return z;
    if (box) return model::PolicyNet::SquashBox(z, box_low, box_high).col(0);
    const float inner = flags.squash == "tanh" ? 1.0f : 1.0f / flags.skill_scale;
    return model::PolicyNet::Squash(z, flags.skill_scale, inner).col(0);
  };
  train::ModeEvaluation recorded, posterior, prior;
  // The choice of skill on the data's own states, offline (no physics): per H-step chunk, the
  // squared error of the decoded actions against the recorded ones for the posterior mean,
  // the prior's mode, and the prior's component whose mean decodes closest (the mode itself for
  // a Gaussian prior): whether the prior holds the data's skill at all, and whether its
  // weights pick it.
  ChunkErrors posterior_error, prior_mode_error, best_component_error;
  std::unique_ptr<FILE, int (*)(FILE*)> chunks_file(nullptr, &std::fclose);
  FILE* chunks_csv = nullptr;
  if (!flags.chunks_csv.empty()) {
    chunks_file.reset(std::fopen(flags.chunks_csv.c_str(), "w"));
    if (!chunks_file) return Fail(kExitFailure, "cannot write " + flags.chunks_csv);
    chunks_csv = chunks_file.get();
    std::fprintf(chunks_csv,
                 "episode,start,gripper_y,gripper_z,gripper_speed,finger_opening,"
                 "posterior_mse,prior_mode_mse,prior_best_component_mse,mode_weight\n");
  }
  dataset::Episode episode;
  for (int e = 0; e < flags.episodes; ++e) {
    auto more = (*reader)->Next(&episode);
    if (!more.ok()) return Fail(kExitFailure, more.status().ToString());
    if (!*more) break;
    const int T = episode.length();
    const std::span<const float> first = episode.observation(0, header.obs_dim);
    auto restart = [&] {
      (*env)->Reset(episode.seed, obs);
      (*env)->PlaceGripper(first[gripper_offset + 1], first[gripper_offset + 2],
                           first[finger_offset]);
      for (int i = 0; i < options.num_blocks; ++i)
        (*env)->PlaceBlock(i, first[blocks_offset + 3 * i + 1], first[blocks_offset + 3 * i + 2]);
      (*env)->WriteObservation(obs);
    };
    auto record = [&](train::ModeEvaluation* way) {
      way->episodes.push_back({.score = (*env)->episode_score().value_or(0.0)});
    };
    // Plays one skill z for H steps; true when the episode ended.
    auto play_skill = [&](const nn::Vector& z) {
      executor->Begin(executed(z));
      for (int t = 0; t < horizon; ++t) {
        const nn::Vector action = executor->Action(t, obs);
        if ((*env)->Step(std::span<const float>(action.data(), action.size()), obs).done)
          return true;
      }
      return false;
    };
    // Each H-step chunk's posterior mean: scored here, played in way 2 below.
    std::vector<nn::Vector> posterior_means;
    for (int start = 0; start + horizon <= T; start += horizon) {
      nn::Tape tape;
      std::vector<nn::Var> steps;
      for (int t = 0; t < horizon; ++t) {
        const std::span<const float> a = episode.action(start + t, header.action_dim);
        steps.push_back(tape.Constant(
            Eigen::Map<const nn::Matrix>(a.data(), static_cast<Eigen::Index>(a.size()), 1)));
      }
      posterior_means.push_back(skills.encoder().Forward(tape, steps).mean.value().col(0));
      auto error_of = [&](const nn::Vector& z) {
        double sum = 0.0;
        const std::vector<nn::Var> decoded =
            skills.decoder().Decode(tape, tape.Constant(executed(z)), {});
        for (int t = 0; t < horizon; ++t)
          sum += (decoded[t].value() - steps[t].value()).squaredNorm();
        return sum / (horizon * header.action_dim);
      };
      posterior_error.Add(error_of(posterior_means.back()));
      const model::PriorDistribution p = skills.prior().Forward(
          tape, tape.Constant(executor->PriorInput(episode.observation(start, header.obs_dim))),
          /*training=*/false);
      prior_mode_error.Add(error_of(p.Mode().col(0)));
      double best = prior_mode_error.last();
      if (!p.is_gaussian()) {
        for (const nn::DiagGaussian& component : p.mixture().components)
          best = std::min(best, error_of(component.mean.value().col(0)));
      }
      best_component_error.Add(best);
      if (chunks_csv != nullptr) {
        const std::span<const float> s = episode.observation(start, header.obs_dim);
        double mode_weight = 1.0;  // the heaviest component's weight
        if (!p.is_gaussian()) {
          const nn::Matrix log_weights = p.mixture().LogWeights().value();
          double heaviest = log_weights(0, 0);
          for (Eigen::Index k = 1; k < log_weights.rows(); ++k)
            heaviest = std::max(heaviest, static_cast<double>(log_weights(k, 0)));
          mode_weight = std::exp(heaviest);
        }
        std::fprintf(chunks_csv, "%d,%d,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.4f\n", e, start,
                     s[gripper_offset + 1], s[gripper_offset + 2],
                     std::hypot(s[velocity_offset + 1], s[velocity_offset + 2]), s[finger_offset],
                     posterior_error.last(), prior_mode_error.last(), best, mode_weight);
      }
    }
    // 1. The recorded actions.
    restart();
    for (int t = 0; t < T; ++t) {
      if ((*env)->Step(episode.action(t, header.action_dim), obs).done) break;
    }
    record(&recorded);
    // 2. Each H-step chunk through the encoder (posterior mean) and the decoder.
    restart();
    for (const nn::Vector& z : posterior_means) {
      if (play_skill(z)) break;
    }
    record(&posterior);
    // 3. The prior's mode z every H steps (unsquashed, as the decoder was trained on), for the
    // same number of skills.
    restart();
    nn::Rng rng(episode.seed);
    for (int start = 0; start + horizon <= T; start += horizon) {
      if (play_skill(executor->SamplePrior(obs, &rng, /*deterministic=*/true))) break;
    }
    record(&prior);
  }
  std::ostringstream json;
  json << "{\"dataset\":\"" << flags.dataset << "\",\"skill_model\":\"" << flags.skill_model
       << "\",\"squash\":\"" << flags.squash << "\",\"skill_scale\":" << flags.skill_scale
       << ",\"episodes\":" << recorded.episodes.size();
  for (auto& [name, way] : {std::pair<const char*, train::ModeEvaluation*>{"recorded", &recorded},
                            {"posterior", &posterior},
                            {"prior_mode", &prior}}) {
    train::Summarize(way, /*has_score=*/true);
    std::fprintf(stderr, "skill-replay: %-10s stacked blocks %.3f +- %.3f over %zu episodes\n",
                 name, way->mean_score, way->score_stderr, way->episodes.size());
    json << ",\"" << name << "\":{\"stacked_blocks\":" << way->mean_score
         << ",\"stacked_blocks_stderr\":" << way->score_stderr << "}";
  }
  json << ",\"chunk_action_mse\":{\"chunks\":" << posterior_error.count();
  for (auto& [name, errors] :
       {std::pair<const char*, const ChunkErrors*>{"posterior", &posterior_error},
        {"prior_mode", &prior_mode_error},
        {"prior_best_component", &best_component_error}}) {
    std::fprintf(stderr,
                 "skill-replay: %-20s action MSE per chunk %.4f +- %.4f over %zu chunks "
                 "(data's states, no physics)\n",
                 name, errors->mean(), errors->stderr_of_mean(), errors->count());
    json << ",\"" << name << "\":" << errors->mean();
  }
  json << "}}";
  std::printf("%s\n", json.str().c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    skill_replay, "skill-replay",
    "Restart block-stacking dataset episodes and replay them: recorded actions, their encoded "
    "skills, the prior",
    22, [](CLI::App* app) {
      auto flags = std::make_shared<SkillReplayFlags>();
      app->add_option("dataset", flags->dataset, "A block_stack dataset (`spirl collect`)")
          ->required()
          ->check(CLI::ExistingFile);
      app->add_option("skill_model", flags->skill_model,
                      "A `spirl pretrain` run directory of an open-loop skill model")
          ->required()
          ->check(CLI::ExistingDirectory);
      app->add_option("--episodes", flags->episodes, "Episodes from the start of the file (20)");
      app->add_option("--squash", flags->squash,
                      "How the posterior and prior skills are executed, as a policy whose mean "
                      "u is the skill: none (z = u, default), tanh (skill_scale * tanh(u), the "
                      "reference's and agent.skill_squash SKILL_SQUASH_TANH) or scaled-tanh "
                      "(skill_scale * tanh(u / skill_scale), SKILL_SQUASH_SCALED_TANH) or box "
                      "(SKILL_SQUASH_BOX with --skill-low / --skill-high)")
          ->check(CLI::IsMember({"none", "tanh", "scaled-tanh", "box"}));
      app->add_option("--skill-low", flags->skill_low,
                      "--squash box's lower ends, one per latent dimension, comma-separated")
          ->delimiter(',');
      app->add_option("--skill-high", flags->skill_high, "--squash box's upper ends")
          ->delimiter(',');
      app->add_option("--skill-scale", flags->skill_scale, "skill_scale of --squash (2)");
      app->add_option("--chunks-csv", flags->chunks_csv,
                      "Also write each H-step chunk's choice errors (the data's state, the "
                      "decoded actions' squared error for the posterior, the prior's mode and "
                      "its best component, the mode's weight) to this CSV");
      app->footer(
          "Each episode restarts from its first recorded state (gripper and block positions;\n"
          "angles and velocities zero) and is played with its recorded actions, with each\n"
          "H-step chunk encoded (posterior mean) and decoded, and with the prior's mode z\n"
          "(unsquashed; `spirl evaluate --prior` executes skill_scale * tanh of it).\n"
          "Prints the stacked blocks at the end of each way, then, offline on the data's own\n"
          "states, each chunk's decoded-action squared error for the posterior mean, the\n"
          "prior's mode and the prior's best component (a mixture's component whose mean\n"
          "decodes closest: does the prior hold the data's skill, do its weights pick it),\n"
          "then one JSON line.");
      return [flags] { return RunSkillReplay(*flags); };
    });

}  // namespace spirl::cli
