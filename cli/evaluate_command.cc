// `spirl evaluate RUN_DIR`: a trained policy (a `spirl train` run directory's config.pbtxt
// and agent.spirlts, or a `spirl run` directory's service_config.pbtxt and agent) measured over
// many fixed-seed episodes on the run's own task, with standard errors: the check behind
// comparisons that the handful of evaluation episodes per training point cannot settle
// (actor/service/policy_evaluation.h).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "cli/command_registry.h"
#include "common/logging/logging.h"
#include "envs/env_factory.h"
#include "train/policy_evaluation.h"

namespace spirl::cli {
namespace {

struct EvaluateFlags {
  std::string run;
  std::string agent;
  std::string csv;
  std::string mode = "both";
  int episodes = 50;
  uint64_t seed = 0;
  bool prior = false;
  float temperature = 1.0f;
};

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "spirl evaluate: %s\n", message.c_str());
  return code;
}

std::string ModeName(bool stochastic) { return stochastic ? "stochastic" : "deterministic"; }

int RunEvaluate(const EvaluateFlags& flags) {
  if (flags.episodes < 1 || flags.episodes > 100000) {
    return Fail(kExitUsage,
                "--episodes must be in [1, 100000], got " + std::to_string(flags.episodes));
  }
  if (Status s = logging::InitLogging("warn", "evaluate"); !s.ok())
    return Fail(kExitUsage, s.ToString());
  if (!(flags.temperature >= 0.0f && flags.temperature <= 10.0f)) {
    return Fail(kExitUsage,
                "--temperature must be in [0, 10], got " + std::to_string(flags.temperature));
  }
  if (flags.prior && !flags.agent.empty())
    return Fail(kExitUsage, "--prior acts with the run's prior; it reads no --agent file");
  std::error_code ec;
  if (!flags.prior && !std::filesystem::is_directory(flags.run, ec)) {
    return Fail(kExitUsage,
                flags.run +
                    " is not a run directory (a TrainConfig or ServiceConfig file is taken only "
                    "with --prior)");
  }
  auto policy = flags.prior ? train::TrainedPolicy::LoadPrior(flags.run)
                            : train::TrainedPolicy::Load(flags.run, flags.agent);
  if (!policy.ok()) {
    return Fail(policy.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure,
                policy.status().ToString());
  }
  (*policy)->set_temperature(flags.temperature);
  auto score_name = envs::EpisodeScoreName((*policy)->config());
  if (!score_name.ok()) return Fail(kExitUsage, score_name.status().ToString());
  train::EvaluationOptions options;
  options.episodes = flags.episodes;
  options.seed = flags.seed;
  options.deterministic = flags.mode != "stochastic";
  options.stochastic = flags.mode != "deterministic";
  auto modes = train::EvaluatePolicy(**policy, options);
  if (!modes.ok()) return Fail(kExitUsage, modes.status().ToString());

  const std::string& score = *score_name;
  std::ostringstream json;
  json << "{\"run_dir\":\"" << flags.run << "\",\"policy\":\"" << (flags.prior ? "prior" : "agent")
       << "\",\"episodes\":" << flags.episodes << ",\"seed\":" << flags.seed;
  if (flags.temperature != 1.0f) json << ",\"temperature\":" << flags.temperature;
  for (const train::ModeEvaluation& m : *modes) {
    const std::string name = ModeName(m.stochastic);
    std::fprintf(stderr, "evaluate: %-13s %d episodes: success %.3f +- %.3f, return %.2f +- %.2f",
                 name.c_str(), flags.episodes, m.success_rate, m.success_stderr, m.mean_return,
                 m.return_stderr);
    json << ",\"" << name << "\":{\"success_rate\":" << m.success_rate
         << ",\"success_stderr\":" << m.success_stderr << ",\"return\":" << m.mean_return
         << ",\"return_stderr\":" << m.return_stderr;
    if (!score.empty()) {
      std::fprintf(stderr, ", %s %.3f +- %.3f (", score.c_str(), m.mean_score, m.score_stderr);
      json << ",\"" << score << "\":" << m.mean_score << ",\"" << score
           << "_stderr\":" << m.score_stderr << ",\"" << score << "_counts\":{";
      bool first = true;
      for (const auto& [value, count] : m.score_counts) {
        std::fprintf(stderr, "%s%ld: %d", first ? "" : ", ", value, count);
        json << (first ? "" : ",") << "\"" << value << "\":" << count;
        first = false;
      }
      std::fprintf(stderr, ")");
      json << "}";
    }
    std::fprintf(stderr, "\n");
    json << "}";
  }
  json << "}";
  if (!flags.csv.empty()) {
    std::ofstream out(flags.csv);
    out << "mode,episode,seed,success,return,length" << (score.empty() ? "" : "," + score) << "\n";
    for (const train::ModeEvaluation& m : *modes) {
      for (size_t e = 0; e < m.episodes.size(); ++e) {
        const envs::EpisodeResult& ep = m.episodes[e];
        out << ModeName(m.stochastic) << "," << e << "," << ep.seed << "," << (ep.success ? 1 : 0)
            << "," << ep.ret << "," << ep.length;
        if (!score.empty()) out << "," << ep.score;
        out << "\n";
      }
    }
    out.close();
    if (!out) return Fail(kExitFailure, "cannot write " + flags.csv);
  }
  std::printf("%s\n", json.str().c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    evaluate, "evaluate",
    "Measure a trained policy (a `spirl train` run) over many fixed-seed episodes", 31,
    [](CLI::App* app) {
      auto flags = std::make_shared<EvaluateFlags>();
      app->add_option("run", flags->run,
                      "`spirl train` run directory (its config.pbtxt and agent.spirlts) or "
                      "`spirl run` directory (service_config.pbtxt); with --prior also a "
                      "TrainConfig or ServiceConfig file")
          ->required()
          ->check(CLI::ExistingPath);
      app->add_option("--episodes", flags->episodes, "Episodes per mode (default 50)");
      app->add_option("--seed", flags->seed,
                      "Seed of the episode set; the same seed gives the same episodes "
                      "for every run of a task (default 0)");
      app->add_option("--mode", flags->mode,
                      "deterministic (the policy's mean), stochastic (its samples) or both")
          ->check(CLI::IsMember({"deterministic", "stochastic", "both"}));
      app->add_option("--agent", flags->agent,
                      "Agent file instead of <run>/agent.spirlts (e.g. <run>/checkpoint.spirlts)");
      app->add_flag("--prior", flags->prior,
                    "Act with the run's frozen prior instead of its agent (the skill prior "
                    "p(z|s), N(0,I) for ssp, the flat prior p(a|s)): the policy before any "
                    "update; deterministic = the prior's mode");
      app->add_option("--temperature", flags->temperature,
                      "Stochastic mode: scale each sample's spread about its mean (for a "
                      "mixture, about the drawn component's mean) by this factor in [0, 10]; "
                      "1 (default) plays the policy as trained, 0 a mixture's drawn "
                      "components' means. A diagnostic of how much sampling noise costs");
      app->add_option("--csv", flags->csv,
                      "Also write one row per episode (mode, episode, seed, success, "
                      "return, length[, score]) to this file");
      app->footer(
          "Prints per mode: success rate, return and, where the domain has one, its episode score\n"
          "(block stacking: stacked_blocks, kitchen: subtasks_completed) as mean +- standard "
          "error,\n"
          "with the score's histogram, on stderr; then one JSON line on stdout.");
      return [flags] { return RunEvaluate(*flags); };
    });

}  // namespace spirl::cli
