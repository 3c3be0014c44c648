// `spirl train [CONFIG]`: phase 2 of SPiRL in one process (sampler + replay + learner), the
// research loop and the oracle for the distributed service (learner/sac/sac_trainer.h).

#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/logging/logging.h"
#include "envs/env_factory.h"
#include "train/sac_trainer.h"

namespace spirl::cli {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop.store(true); }

struct TrainFlags {
  std::string config_path, skill_model, flat_prior, run_dir, layout, method;
  uint64_t env_steps = 0, eval_every = 0;
  uint32_t warmup = 0;
  int64_t seed = -1;
  uint32_t threads = 0;
  bool resume = false;
  bool keep_agents = false;
};

int RunTrain(const TrainFlags& flags) {
  proto::TrainConfig config;
  if (!flags.config_path.empty()) {
    auto loaded = config::LoadTextConfig<proto::TrainConfig>(flags.config_path);
    if (!loaded.ok()) {
      std::fprintf(stderr, "spirl train: %s\n", loaded.status().ToString().c_str());
      return kExitUsage;
    }
    config = *loaded;
  }
  if (!flags.skill_model.empty()) config.set_skill_model(flags.skill_model);
  if (config.skill_model().empty()) config.set_skill_model("runs/pretrain");
  if (!flags.flat_prior.empty()) config.set_flat_prior(flags.flat_prior);
  if (config.flat_prior().empty()) config.set_flat_prior("runs/flat_prior");
  if (!flags.run_dir.empty()) config.mutable_run()->set_run_dir(flags.run_dir);
  if (config.run().run_dir().empty()) config.mutable_run()->set_run_dir("runs/train");
  if (!flags.layout.empty()) {
    auto domain = config::TrainDomain(config);
    if (domain.ok() && *domain != config::kMazeDomain) {
      std::fprintf(stderr,
                   "spirl train: --layout is a maze setting; the config's domain is \"%s\"\n",
                   domain->c_str());
      return kExitUsage;
    }
    config.mutable_env()->set_layout(flags.layout);
  }
  if (flags.env_steps > 0) config.set_env_steps(flags.env_steps);
  if (flags.eval_every > 0) config.set_eval_every(flags.eval_every);
  if (flags.warmup > 0) config.set_warmup_transitions(flags.warmup);
  if (flags.seed >= 0) config.mutable_run()->set_seed(static_cast<uint64_t>(flags.seed));
  if (flags.threads > 0) config.mutable_run()->set_threads(flags.threads);
  if (flags.keep_agents) config.set_keep_eval_agents(true);
  std::vector<std::string> method_notes;  // settings --method cleared, logged below
  if (!flags.method.empty()) {
    static const std::map<std::string, proto::SacMethod> kMethods = {
        {"spirl", proto::SPIRL},
        {"ssp", proto::SSP_NO_PRIOR},
        {"ssp-entropy", proto::SSP_ENTROPY},
        {"sac", proto::FLAT_SAC},
        {"flat-prior", proto::FLAT_PRIOR},
        {"bc-sac", proto::BC_SAC}};
    auto it = kMethods.find(flags.method);
    if (it == kMethods.end()) {
      std::fprintf(
          stderr,
          "spirl train: --method must be spirl, ssp, ssp-entropy, sac, flat-prior or bc-sac, got "
          "'%s'\n",
          flags.method.c_str());
      return kExitUsage;
    }
    method_notes = config::SwitchMethod(&config, it->second);
  }
  if (Status s = logging::InitLogging(
          config.run().log_level().empty() ? "info" : config.run().log_level(), "train");
      !s.ok()) {
    std::fprintf(stderr, "spirl train: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  for (const std::string& note : method_notes) spdlog::info("--method {}: {}", flags.method, note);
  auto trainer = train::SacTrainer::Create(config, flags.resume);
  if (!trainer.ok()) {
    std::fprintf(stderr, "spirl train: %s\n", trainer.status().ToString().c_str());
    return trainer.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto result = (*trainer)->Run(&g_stop);
  if (!result.ok()) {
    std::fprintf(stderr, "spirl train: %s\n", result.status().ToString().c_str());
    return kExitFailure;
  }
  // Domains with an episode score (block stacking: stacked blocks) report it too.
  auto score_name = envs::EpisodeScoreName((*trainer)->config());
  const std::string score = score_name.ok() ? *score_name : "";
  const std::string score_json =
      score.empty() ? "" : ",\"" + score + "\":" + std::to_string(result->mean_score);
  std::printf(
      "{\"run_dir\":\"%s\",\"env_steps\":%lld,\"updates\":%lld,\"success_rate\":%.3f,\"return\":%."
      "2f%s}\n",
      (*trainer)->config().run().run_dir().c_str(), static_cast<long long>((*trainer)->env_steps()),
      static_cast<long long>((*trainer)->updates()), result->success_rate, result->mean_return,
      score_json.c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    train, "train", "Prior-regularised SAC in one process (sampler + replay + learner)", 30,
    [](CLI::App* app) {
      auto flags = std::make_shared<TrainFlags>();
      app->add_option("config", flags->config_path,
                      "TrainConfig (.pbtxt); omitted = SPiRL on the demo maze")
          ->check(CLI::ExistingFile);
      app->add_option("--skill-model", flags->skill_model,
                      "`spirl pretrain` run dir (default runs/pretrain)");
      app->add_option("--run-dir", flags->run_dir, "Override run.run_dir (default runs/train)");
      app->add_option("--layout", flags->layout,
                      "Override env.layout (built-in name, random:RxC:SEED, or file)");
      app->add_option(
          "--flat-prior", flags->flat_prior,
          "`spirl pretrain --flat` run dir for flat-prior / bc-sac (default runs/flat_prior)");
      app->add_option("--method", flags->method,
                      "spirl (default), ssp (skill space, KL to N(0,I)), ssp-entropy (skill "
                      "space, entropy bonus: the reference's no-prior baseline), sac (flat, "
                      "entropy), flat-prior (flat, KL to p(a|s)) or bc-sac (flat, entropy, "
                      "BC-initialised policy). Switching between a KL and an entropy method "
                      "clears the config's target_divergence (and kl_estimate), logged");
      app->add_option("--env-steps", flags->env_steps,
                      "Environment steps after warm-up (default 300000)");
      app->add_option("--eval-every", flags->eval_every,
                      "Environment steps between evaluations (default 20000)");
      app->add_option("--warmup", flags->warmup,
                      "Warm-up transitions before updates (default 5000)");
      app->add_option("--seed", flags->seed, "Override run.seed");
      app->add_option("--threads", flags->threads,
                      "Override run.threads: 1 or 2 threads for the SAC update (2 fits the "
                      "critics in two halves in parallel; same results; default 1)")
          ->check(CLI::Range(1, 2));
      app->add_flag("--keep-agents", flags->keep_agents,
                    "Also keep the agent of every evaluation, as "
                    "<run_dir>/agents/agent_<env steps>.spirlts (keep_eval_agents; for "
                    "`spirl evaluate RUN --agent FILE`)");
      app->add_flag(
          "--resume", flags->resume,
          "Continue from <run_dir>/checkpoint.spirlts (exact with checkpoint_replay: true)");
      app->footer(
          "Writes <run_dir>/config.pbtxt, metrics.csv, checkpoint.spirlts (at episode boundaries "
          "every\n"
          "checkpoint_every env steps, at the end and on Ctrl-C) and agent.spirlts. Ctrl-C stops;\n"
          "--resume continues from the checkpoint (with --env-steps, a finished run trains "
          "longer;\n"
          "with --run-dir, a copy of a run directory continues apart from the original).");
      return [flags] { return RunTrain(*flags); };
    });

}  // namespace spirl::cli
