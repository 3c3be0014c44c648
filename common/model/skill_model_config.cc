#include "common/model/skill_model_config.h"

namespace spirl::model {

std::vector<std::string> DefaultPriorObsParts(const std::string& domain) {
  if (domain == "maze") return {"walls", "velocity"};
  if (domain == "block_stack") return DefaultDecoderObsParts(domain);
  return {};
}

std::vector<std::string> DefaultDecoderObsParts(const std::string& domain) {
  if (domain == "block_stack") {
    return {"gripper_position", "gripper_velocity", "gripper_angle", "finger_opening",
            "nearby_blocks"};
  }
  return {};
}

void ResolveSkillModelConfig(proto::SkillModelConfig* c, const std::string& domain,
                             config::ConfigErrors errors) {
  if (c->horizon() == 0) c->set_horizon(10);
  if (c->latent_dim() == 0) c->set_latent_dim(10);
  if (c->hidden() == 0) c->set_hidden(128);
  if (c->decoder() == proto::SkillModelConfig::DECODER_DEFAULT)
    c->set_decoder(proto::SkillModelConfig::OPEN_LOOP);
  if (c->closed_loop_layers() == 0) c->set_closed_loop_layers(5);
  if (c->prior() == proto::SkillModelConfig::PRIOR_DEFAULT)
    c->set_prior(proto::SkillModelConfig::GAUSSIAN);
  if (c->gmm_components() == 0) c->set_gmm_components(5);
  if (c->prior_layers() == 0) c->set_prior_layers(7);
  if (c->prior_obs_parts().empty()) {
    for (const std::string& part : DefaultPriorObsParts(domain)) c->add_prior_obs_parts(part);
  }
  if (c->decoder_obs_parts().empty() && c->decoder() == proto::SkillModelConfig::CLOSED_LOOP) {
    for (const std::string& part : DefaultDecoderObsParts(domain)) c->add_decoder_obs_parts(part);
  }
  if (c->log_std_min() == 0.0f && c->log_std_max() == 0.0f) {
    c->set_log_std_min(-10.0f);
    c->set_log_std_max(2.0f);
  }
  errors.RequireInRange<uint32_t>("horizon", c->horizon(), 1, 1000);
  errors.RequireInRange<uint32_t>("latent_dim", c->latent_dim(), 1, 1024);
  errors.RequireInRange<uint32_t>("hidden", c->hidden(), 1, 8192);
  errors.RequireInRange<uint32_t>("closed_loop_layers", c->closed_loop_layers(), 1, 64);
  errors.RequireInRange<uint32_t>("gmm_components", c->gmm_components(), 1, 64);
  errors.RequireInRange<uint32_t>("prior_layers", c->prior_layers(), 1, 64);
  if (!(c->log_std_min() < c->log_std_max()))
    errors.Add("log_std_min", "must be below log_std_max");
}

}  // namespace spirl::model
