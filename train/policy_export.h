#pragma once
// Exporting a trained agent as a small, self-contained run directory that `spirl evaluate`
// (and `render-* --run`) can score anywhere: config.pbtxt, agent.spirlts with the policy's
// tensors only (no critics, targets or optimiser moments), and the pretrained models the
// policy needs (skill model and/or flat prior), referred to by paths relative to the
// directory. What `results/<domain>/<method>_s<seed>/` holds.
// Threading: plain functions.

#include <cstdint>
#include <string>

#include "common/status.h"
#include "proto/sac.pb.h"

namespace spirl::train {

struct PolicyExportOptions {
  std::string run_dir;     // a `spirl train` run directory (config.pbtxt + an agent file)
  std::string agent_file;  // default <run_dir>/agent.spirlts
  std::string out_dir;     // created if missing; its config.pbtxt and agent.spirlts are replaced
  // Where the exported config finds the pretrained models, relative to out_dir. Empty = copy
  // them into out_dir/skill_model and out_dir/flat_prior. Given (e.g. "../skill_model", for
  // models shared by several exports): that directory must already hold the same model files
  // (byte for byte) as the run's, or the export fails.
  std::string skill_model_path;
  std::string flat_prior_path;
};

struct PolicyExportSummary {
  int64_t agent_bytes = 0;   // the exported agent.spirlts
  int64_t copied_bytes = 0;  // pretrained-model files copied
  std::string skill_model;   // as written in the exported config ("" when none)
  std::string flat_prior;
};

// Errors: kNotFound / kDataLoss for a missing or corrupt run, agent or model file;
// kFailedPrecondition when a shared model directory differs from the run's; kInternal when
// out_dir cannot be written. The export is checked by loading it back (TrainedPolicy::Load).
StatusOr<PolicyExportSummary> ExportPolicy(const PolicyExportOptions& options);

// The run's config with relative skill_model / flat_prior paths resolved against `run_dir`
// where `run_dir/<path>` exists (exported directories), else left as given (relative to
// the working directory, as `spirl train` wrote them).
proto::TrainConfig ResolveRunRelativeModelPaths(const std::string& run_dir,
                                                proto::TrainConfig config);

}  // namespace spirl::train
