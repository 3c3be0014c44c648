// `spirl pretrain CONFIG`: phase 1 of SPiRL, learning the skill VAE and the skill prior from
// an offline dataset (see learner/pretrain/pretrainer.h for the run directory's contents).

#include <csignal>
#include <cstdio>
#include <string>

#include "cli/command_registry.h"
#include "common/config/text_config.h"
#include "common/logging/logging.h"
#include "learner/pretrain/flat_prior_trainer.h"
#include "learner/pretrain/pretrainer.h"

namespace spirl::cli {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop.store(true); }

struct PretrainFlags {
  std::string config_path;
  bool resume = false;
  bool flat = false;
  std::string dataset, run_dir;
  uint64_t steps = 0;
  int64_t seed = -1;
  uint32_t threads = 0;
};

int RunPretrain(const PretrainFlags& flags) {
  proto::PretrainConfig config;
  if (!flags.config_path.empty()) {
    auto loaded = config::LoadTextConfig<proto::PretrainConfig>(flags.config_path);
    if (!loaded.ok()) {
      std::fprintf(stderr, "spirl pretrain: %s\n", loaded.status().ToString().c_str());
      return kExitUsage;
    }
    config = *loaded;
  }
  if (!flags.dataset.empty()) config.set_dataset(flags.dataset);
  if (!flags.run_dir.empty()) config.mutable_run()->set_run_dir(flags.run_dir);
  if (flags.steps > 0) config.set_steps(flags.steps);
  if (flags.seed >= 0) config.mutable_run()->set_seed(static_cast<uint64_t>(flags.seed));
  if (flags.threads > 0) config.mutable_run()->set_threads(flags.threads);
  if (config.dataset().empty()) config.set_dataset("data/maze.spirlds");
  if (flags.flat) config.set_flat(true);
  if (config.run().run_dir().empty())
    config.mutable_run()->set_run_dir(config.flat() ? "runs/flat_prior" : "runs/pretrain");
  if (Status s = logging::InitLogging(
          config.run().log_level().empty() ? "info" : config.run().log_level(), "pretrain");
      !s.ok()) {
    std::fprintf(stderr, "spirl pretrain: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  if (config.flat()) {
    if (flags.resume) {
      std::fprintf(stderr, "spirl pretrain: --resume is not supported in flat mode\n");
      return kExitUsage;
    }
    auto flat = learner::FlatPriorTrainer::Create(config);
    if (!flat.ok()) {
      std::fprintf(stderr, "spirl pretrain: %s\n", flat.status().ToString().c_str());
      return flat.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
    }
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    auto nll = (*flat)->Run(&g_stop);
    if (!nll.ok()) {
      std::fprintf(stderr, "spirl pretrain: %s\n", nll.status().ToString().c_str());
      return kExitFailure;
    }
    std::printf("{\"run_dir\":\"%s\",\"flat\":true,\"val_nll\":%.5f}\n",
                config.run().run_dir().c_str(), *nll);
    return kExitOk;
  }
  auto trainer = learner::Pretrainer::Create(config, flags.resume);
  if (!trainer.ok()) {
    std::fprintf(stderr, "spirl pretrain: %s\n", trainer.status().ToString().c_str());
    return trainer.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto result = (*trainer)->Run(&g_stop);
  if (!result.ok()) {
    std::fprintf(stderr, "spirl pretrain: %s\n", result.status().ToString().c_str());
    return kExitFailure;
  }
  const learner::SkillLossMeans& v = *result;
  std::printf(
      "{\"run_dir\":\"%s\",\"steps\":%lld,\"val_reconstruction\":%.6f,\"val_baseline_"
      "reconstruction\":%.6f,"
      "\"val_kl\":%.5f,\"val_prior_nll\":%.5f}\n",
      (*trainer)->config().run().run_dir().c_str(), static_cast<long long>((*trainer)->step()),
      v.reconstruction, v.baseline_reconstruction, v.kl, v.prior_nll);
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    pretrain, "pretrain",
    "Learn the skill VAE and the state-conditioned skill prior from a dataset (phase 1)", 20,
    [](CLI::App* app) {
      auto flags = std::make_shared<PretrainFlags>();
      app->add_option("config", flags->config_path,
                      "PretrainConfig (.pbtxt); omitted = reference defaults on data/maze.spirlds")
          ->check(CLI::ExistingFile);
      app->add_flag("--resume", flags->resume,
                    "Continue the run in run_dir from its checkpoint, exactly");
      app->add_flag(
          "--flat", flags->flat,
          "Flat mode: learn a flat action prior p(a|s) (= behaviour cloning) instead of skills; "
          "default run dir runs/flat_prior");
      app->add_option("--dataset", flags->dataset, "Override the config's dataset path");
      app->add_option("--run-dir", flags->run_dir, "Override run.run_dir (default runs/pretrain)");
      app->add_option("--steps", flags->steps, "Override the number of optimisation steps");
      app->add_option("--seed", flags->seed, "Override run.seed");
      app->add_option("--threads", flags->threads,
                      "Override run.threads: 1 or 2 (2 runs the skill prior's part of each step "
                      "beside the encoder's and decoder's; same results; default 1; flat mode "
                      "uses one)")
          ->check(CLI::Range(1, 2));
      app->footer(
          "Writes <run_dir>/config.pbtxt, metrics.csv, checkpoint.spirlts and "
          "skill_model.{spirlts,pbtxt}.\n"
          "Ctrl-C writes a checkpoint and stops; --resume continues with identical losses.");
      return [flags] { return RunPretrain(*flags); };
    });

}  // namespace spirl::cli
