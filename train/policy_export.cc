#include "train/policy_export.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "common/config/text_config.h"
#include "common/config/train_config.h"
#include "common/io/tensor_io.h"
#include "common/model/actor_models.h"
#include "env_spec/env_spec.h"
#include "train/run_task_config.h"
#include "train/trained_policy.h"

namespace spirl::train {
namespace {

namespace fs = std::filesystem;

StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot read " + path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Copies `files` of `from` into out_dir/`into`, or (with `shared`, relative to out_dir)
// checks that the shared directory holds the same bytes. Returns the path for the config.
StatusOr<std::string> PlaceModel(const std::string& from, const std::vector<std::string>& files,
                                 const std::string& out_dir, const std::string& into,
                                 const std::string& shared, int64_t* copied_bytes) {
  const std::string target = shared.empty() ? into : shared;
  const std::string target_dir = out_dir + "/" + target;
  std::error_code ec;
  if (shared.empty()) fs::create_directories(target_dir, ec);
  if (ec) return InternalError("cannot create " + target_dir + ": " + ec.message());
  for (const std::string& file : files) {
    SPIRL_ASSIGN_OR_RETURN(std::string bytes, ReadFile(from + "/" + file));
    const std::string dest = target_dir + "/" + file;
    if (!shared.empty()) {
      StatusOr<std::string> there = ReadFile(dest);
      if (!there.ok() || *there != bytes) {
        return FailedPreconditionError(dest + (there.ok() ? " differs from " : " is missing; ") +
                                       from + "/" + file +
                                       " (a shared model directory must hold the run's model)");
      }
      continue;
    }
    std::ofstream out(dest, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) return InternalError("cannot write " + dest);
    *copied_bytes += static_cast<int64_t>(bytes.size());
  }
  return target;
}

}  // namespace

proto::TrainConfig ResolveRunRelativeModelPaths(const std::string& run_dir,
                                                proto::TrainConfig config) {
  auto resolve = [&](const std::string& path) {
    if (path.empty() || fs::path(path).is_absolute()) return path;
    const fs::path in_run = fs::path(run_dir) / path;
    std::error_code ec;
    return fs::is_directory(in_run, ec) ? in_run.lexically_normal().string() : path;
  };
  config.set_skill_model(resolve(config.skill_model()));
  config.set_flat_prior(resolve(config.flat_prior()));
  return config;
}

StatusOr<PolicyExportSummary> ExportPolicy(const PolicyExportOptions& o) {
  const std::string config_path = RunConfigPath(o.run_dir);
  SPIRL_ASSIGN_OR_RETURN(proto::TrainConfig stored, LoadTrainConfigOf(config_path));
  proto::TrainConfig config = ResolveRunRelativeModelPaths(o.run_dir, stored);
  SPIRL_RETURN_IF_ERROR(config::ValidateTrainConfig(&config).WithContext(config_path));
  SPIRL_ASSIGN_OR_RETURN(envs::EnvSpec spec, envs::EnvSpecFor(config));
  SPIRL_ASSIGN_OR_RETURN(model::ActorModels models,
                         model::BuildActorModels(config, spec.observation, spec.action.dim));

  // The policy's tensors, as TrainedPolicy reads them.
  const std::string agent_path = o.agent_file.empty() ? o.run_dir + "/agent.spirlts" : o.agent_file;
  SPIRL_ASSIGN_OR_RETURN(proto::TensorSet agent, io::LoadTensorSet(agent_path));
  proto::TensorSet policy_only = PolicyTensorsOf(agent, *models.policy);
  policy_only.set_model("sac_policy");
  policy_only.set_version(agent.version());
  const size_t expected = models.policy->State().size();
  if (static_cast<size_t>(policy_only.tensors_size()) != expected) {
    return DataLossError(agent_path + " lacks some of the policy's " + std::to_string(expected) +
                         " tensors");
  }

  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) return InternalError("cannot create " + o.out_dir + ": " + ec.message());
  PolicyExportSummary summary;
  proto::TrainConfig exported = stored;
  if (config::IsSkillMethod(config.agent().method())) {
    SPIRL_ASSIGN_OR_RETURN(
        summary.skill_model,
        PlaceModel(config.skill_model(),
                   {model::kSkillModelSpecFile, model::kSkillModelWeightsFile}, o.out_dir,
                   "skill_model", o.skill_model_path, &summary.copied_bytes));
    exported.set_skill_model(summary.skill_model);
  } else {
    exported.clear_skill_model();
  }
  if (config::UsesFlatPrior(config.agent().method())) {
    SPIRL_ASSIGN_OR_RETURN(
        summary.flat_prior,
        PlaceModel(config.flat_prior(), {model::kFlatPriorSpecFile, model::kFlatPriorWeightsFile},
                   o.out_dir, "flat_prior", o.flat_prior_path, &summary.copied_bytes));
    exported.set_flat_prior(summary.flat_prior);
  } else {
    exported.clear_flat_prior();
  }
  const std::string out_agent = o.out_dir + "/agent.spirlts";
  SPIRL_RETURN_IF_ERROR(io::SaveTensorSet(out_agent, policy_only));
  SPIRL_RETURN_IF_ERROR(config::SaveTextConfig(o.out_dir + "/config.pbtxt", exported));
  summary.agent_bytes = static_cast<int64_t>(fs::file_size(out_agent, ec));
  // The export must load on its own.
  StatusOr<std::unique_ptr<TrainedPolicy>> check = TrainedPolicy::Load(o.out_dir);
  if (!check.ok()) return check.status().WithContext("the export does not load back");
  return summary;
}

}  // namespace spirl::train
