#include "learner/pretrain/pretrain_config.h"

#include "common/config/config_errors.h"
#include "common/config/run_config.h"
#include "common/dataset/dataset_reader.h"
#include "common/model/skill_model_config.h"

namespace spirl::learner {

Status ValidatePretrainConfig(proto::PretrainConfig* c, const std::string& domain) {
  config::ConfigErrors errors;
  config::ValidateRunConfig(c->mutable_run(), errors.Nested("run"));
  errors.RequireNonEmpty("dataset", c->dataset());
  model::ResolveSkillModelConfig(c->mutable_model(), domain, errors.Nested("model"));
  if (c->beta() == 0.0f) c->set_beta(1e-2f);
  if (c->learning_rate() == 0.0f) c->set_learning_rate(1e-3f);
  if (c->batch_size() == 0) c->set_batch_size(128);
  if (c->steps() == 0) c->set_steps(20000);
  if (c->validation_fraction() == 0.0f) c->set_validation_fraction(0.1f);
  if (c->validation_every() == 0) c->set_validation_every(1000);
  if (c->validation_batches() == 0) c->set_validation_batches(8);
  if (c->checkpoint_every() == 0) c->set_checkpoint_every(2000);
  if (c->log_every() == 0) c->set_log_every(100);
  errors.RequireInRange("beta", c->beta(), 0.0f, 100.0f);
  errors.RequireInRange("learning_rate", c->learning_rate(), 1e-7f, 1.0f);
  errors.RequireInRange<uint32_t>("batch_size", c->batch_size(), 2, 65536);
  errors.RequireInRange("grad_clip_norm", c->grad_clip_norm(), 0.0f, 1e6f);
  errors.RequireInRange("validation_fraction", c->validation_fraction(), 0.0f, 0.9f);
  if (c->checkpoint_every() % c->log_every() != 0) {
    errors.Add("checkpoint_every",
               "must be a multiple of log_every (" + std::to_string(c->log_every()) + ")");
  }
  return errors.ToStatus();
}

StatusOr<std::string> ResolvePretrainConfig(proto::PretrainConfig* config) {
  if (config->dataset().empty())
    return InvalidArgumentError("dataset: must be set to a `spirl collect` file");
  std::string domain;
  {
    SPIRL_ASSIGN_OR_RETURN(auto reader, dataset::DatasetReader::Open(config->dataset()));
    domain = reader->header().domain;
  }
  SPIRL_RETURN_IF_ERROR(ValidatePretrainConfig(config, domain));
  return domain;
}

}  // namespace spirl::learner
