// `spirl export RUN OUT`: a trained agent as a small self-contained run directory (its
// config, the policy's tensors only, and the pretrained models it needs, by relative path)
// that `spirl evaluate OUT` scores anywhere: what results/<domain>/<method>_s<seed>/ hold.

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "common/logging/logging.h"
#include "train/policy_export.h"

namespace spirl::cli {
namespace {

int RunExport(const train::PolicyExportOptions& options) {
  if (Status s = logging::InitLogging("warn", "export"); !s.ok()) {
    std::fprintf(stderr, "spirl export: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  StatusOr<train::PolicyExportSummary> summary = train::ExportPolicy(options);
  if (!summary.ok()) {
    std::fprintf(stderr, "spirl export: %s\n", summary.status().ToString().c_str());
    return summary.status().code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
  }
  std::fprintf(stderr, "export: %s -> %s (agent %lld bytes, %lld bytes of models copied)\n",
               options.run_dir.c_str(), options.out_dir.c_str(),
               static_cast<long long>(summary->agent_bytes),
               static_cast<long long>(summary->copied_bytes));
  std::printf(
      "{\"run_dir\":\"%s\",\"out\":\"%s\",\"agent_bytes\":%lld,\"copied_bytes\":%lld,"
      "\"skill_model\":\"%s\",\"flat_prior\":\"%s\"}\n",
      options.run_dir.c_str(), options.out_dir.c_str(),
      static_cast<long long>(summary->agent_bytes), static_cast<long long>(summary->copied_bytes),
      summary->skill_model.c_str(), summary->flat_prior.c_str());
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(
    export_policy, "export",
    "Write a trained agent as a small self-contained directory that `spirl evaluate` scores", 32,
    [](CLI::App* app) {
      auto options = std::make_shared<train::PolicyExportOptions>();
      app->add_option(
             "run", options->run_dir,
             "`spirl train` run directory (its config.pbtxt and agent.spirlts) or `spirl run` "
             "directory (its service_config.pbtxt)")
          ->required()
          ->check(CLI::ExistingDirectory);
      app->add_option("out", options->out_dir,
                      "Output directory (created; its config.pbtxt and agent.spirlts are replaced)")
          ->required();
      app->add_option("--agent", options->agent_file,
                      "Agent file instead of <run>/agent.spirlts (e.g. <run>/checkpoint.spirlts)");
      app->add_option("--skill-model", options->skill_model_path,
                      "Path, relative to OUT, of a directory that already holds the run's skill "
                      "model (e.g. ../skill_model, shared by several exports); default: copy it "
                      "into OUT/skill_model");
      app->add_option("--flat-prior", options->flat_prior_path,
                      "The same for the flat prior (flat-prior, bc-sac); default: copy it into "
                      "OUT/flat_prior");
      app->footer(
          "OUT gets config.pbtxt (the run's, with the model paths relative to OUT), agent.spirlts\n"
          "(the policy's tensors only: no critics or optimiser state) and the models it needs.\n"
          "The export is loaded back before the command succeeds. Prints one JSON line.");
      return [options] { return RunExport(*options); };
    });

}  // namespace spirl::cli
