#include "common/model/policy_net.h"

#include <cmath>
#include <string>
#include <vector>

#include "common/config/train_config.h"

namespace spirl::model {
namespace {

std::vector<std::string> Names(const google::protobuf::RepeatedPtrField<std::string>& names) {
  return {names.begin(), names.end()};
}

nn::Matrix Select(const ObsSelector& selector, const nn::Matrix& obs) {
  nn::Matrix out(selector.dim(), obs.cols());
  for (Eigen::Index i = 0; i < obs.cols(); ++i) {
    selector.Apply(std::span<const float>(obs.col(i).data(), obs.rows()),
                   std::span<float>(out.col(i).data(), selector.dim()));
  }
  return out;
}

}  // namespace

StatusOr<std::unique_ptr<PolicyNet>> PolicyNet::Create(const proto::SacAgentConfig& config,
                                                       const ObsSpec& spec, int action_dim,
                                                       const proto::SkillModelConfig* prior_config,
                                                       nn::Rng* init) {
  const proto::SacMethod method = config.method();
  auto net = std::unique_ptr<PolicyNet>(new PolicyNet());
  net->action_dim_ = action_dim;
  net->action_scale_ = config::IsSkillMethod(method) ? config.skill_scale() : 1.0f;
  if (config::IsKlSkillMethod(method) && config.skill_squash() == proto::SKILL_SQUASH_SCALED_TANH) {
    net->inner_scale_ = 1.0f / config.skill_scale();
  }
  if (config::IsKlSkillMethod(method) && config.skill_squash() == proto::SKILL_SQUASH_BOX) {
    if (config.skill_low_size() != action_dim || config.skill_high_size() != action_dim) {
      return InvalidArgumentError(
          "agent.skill_low / skill_high have " + std::to_string(config.skill_low_size()) + " / " +
          std::to_string(config.skill_high_size()) + " entries; the skills have " +
          std::to_string(action_dim) + " latent dimensions (`spirl skill-range` prints the box)");
    }
    const Eigen::Map<const nn::Vector> low(config.skill_low().data(), action_dim);
    const Eigen::Map<const nn::Vector> high(config.skill_high().data(), action_dim);
    net->box_centre_ = 0.5f * (low + high);
    net->box_half_ = 0.5f * (high - low);
  }
  if (config::HasPriorShapedPolicy(method)) {
    if (prior_config == nullptr) {
      return InvalidArgumentError(proto::SacMethod_Name(method) +
                                  " needs the pretrained prior's model config");
    }
    auto prior_select = ObsSelector::Create(spec, Names(prior_config->prior_obs_parts()));
    if (!prior_select.ok())
      return prior_select.status().WithContext("prior_obs_parts of the pretrained prior");
    net->prior_select_ = *prior_select;
    net->prior_dim_ = net->prior_select_.dim();
    if (config.policy_extra_obs_parts_size() > 0) {
      auto extra = ObsSelector::Create(spec, Names(config.policy_extra_obs_parts()));
      if (!extra.ok()) return extra.status().WithContext("agent.policy_extra_obs_parts");
      net->extra_select_ = *extra;
      net->extra_dim_ = net->extra_select_.dim();
    }
    if (static_cast<int>(prior_config->latent_dim()) != action_dim) {
      return InvalidArgumentError("the pretrained prior models " +
                                  std::to_string(prior_config->latent_dim()) +
                                  " dims, the agent acts in " + std::to_string(action_dim));
    }
    proto::SkillModelConfig policy_config = *prior_config;
    if (config.mixture_policy()) {
      if (prior_config->prior() != proto::SkillModelConfig::GMM) {
        return InvalidArgumentError(
            "agent.mixture_policy copies a Gaussian-mixture prior, but the pretrained prior is "
            "a single Gaussian (prior: GAUSSIAN); remove the field or pretrain with prior: GMM");
      }
      net->mixture_ = true;
    } else {
      policy_config.set_prior(proto::SkillModelConfig::GAUSSIAN);
    }
    auto policy = std::make_unique<SkillPriorNet>("policy", policy_config,
                                                  net->prior_dim_ + net->extra_dim_, init);
    net->skill_policy_ = policy.get();
    net->module_ = std::move(policy);
  } else {
    SPIRL_ASSIGN_OR_RETURN(net->prior_select_,
                           ObsSelector::Create(spec, Names(config.policy_extra_obs_parts())));
    net->prior_dim_ = net->prior_select_.dim();
    auto policy = std::make_unique<nn::Mlp>(
        "policy",
        nn::MlpSpec{
            .input = net->prior_dim_,
            .hidden = {config.flat_policy_hidden().begin(), config.flat_policy_hidden().end()},
            .output = 2 * action_dim,
            .activation = nn::Activation::kLeakyRelu,
            .leaky_slope = 0.2f},
        init);
    net->flat_policy_ = policy.get();
    net->module_ = std::move(policy);
  }
  return net;
}

nn::Matrix PolicyNet::PriorInput(const nn::Matrix& obs) const { return Select(prior_select_, obs); }

nn::Matrix PolicyNet::Input(const nn::Matrix& obs) const {
  nn::Matrix prior = Select(prior_select_, obs);
  if (extra_dim_ == 0) return prior;
  nn::Matrix in(prior_dim_ + extra_dim_, obs.cols());
  in.topRows(prior_dim_) = prior;
  in.bottomRows(extra_dim_) = Select(extra_select_, obs);
  return in;
}

void PolicyNet::UseSpreadOf(SkillPriorNet* prior, float log_shift) {
  SPIRL_CHECK(mixture_ && prior != nullptr && prior->is_mixture() &&
                  prior->output_dim() == skill_policy_->output_dim(),
              "UseSpreadOf: a mixture policy and a prior with the same components");
  spread_source_ = prior;
  spread_log_shift_ = log_shift;
}

model::PriorDistribution PolicyNet::ForwardDistribution(nn::Tape& tape, const nn::Matrix& obs,
                                                        const nn::Matrix* spread_output) {
  if (!mixture_) return model::PriorDistribution(Forward(tape, obs));
  model::PriorDistribution pi =
      skill_policy_->Forward(tape, tape.Constant(Input(obs)), /*training=*/false);
  if (spread_source_ == nullptr) return pi;
  const nn::Var source_out =
      spread_output != nullptr
          ? tape.Constant(*spread_output)
          : spread_source_->Output(tape, tape.Constant(PriorInput(obs)), /*training=*/false);
  const model::PriorDistribution source = spread_source_->Distribution(source_out);
  nn::GaussianMixture mixture = pi.mixture();
  for (size_t k = 0; k < mixture.components.size(); ++k) {
    mixture.components[k].log_std = tape.Constant(
        nn::Matrix(source.mixture().components[k].log_std.value().array() + spread_log_shift_));
  }
  return model::PriorDistribution(std::move(mixture));
}

nn::DiagGaussian PolicyNet::Forward(nn::Tape& tape, const nn::Matrix& obs) {
  SPIRL_CHECK(!mixture_, "PolicyNet::Forward: a mixture policy has no single Gaussian");
  nn::Var in = tape.Constant(Input(obs));
  if (skill_policy_ != nullptr)
    return skill_policy_->Forward(tape, in, /*training=*/false).gaussian();
  return nn::DiagGaussian::FromMeanLogStd(flat_policy_->Forward(tape, in, false),
                                          nn::LogStdBounds{-10.0f, 2.0f});
}

nn::Matrix PolicyNet::Act(const nn::Matrix& obs, nn::Rng* rng, bool deterministic,
                          float temperature) {
  nn::Tape tape;
  if (mixture_) {
    model::PriorDistribution pi = ForwardDistribution(tape, obs);
    return Execute(deterministic ? pi.Mode() : pi.SampleAtTemperature(tape, rng, temperature));
  }
  nn::DiagGaussian pi = Forward(tape, obs);
  if (!deterministic && temperature != 1.0f)
    return Execute(PriorDistribution(pi).SampleAtTemperature(tape, rng, temperature));
  nn::Var u = deterministic ? pi.mean : pi.Sample(tape, rng);
  return Execute(u).value();
}

nn::Var PolicyNet::Execute(const nn::Var& u) const {
  if (box_centre_.size() > 0) {
    nn::Tape& tape = *u.tape();
    const nn::Var centre = tape.Constant(box_centre_.replicate(1, u.cols()));
    const nn::Var half = tape.Constant(box_half_.replicate(1, u.cols()));
    return nn::Add(centre, nn::Mul(half, nn::Tanh(nn::Div(nn::Sub(u, centre), half))));
  }
  return nn::Scale(nn::Tanh(inner_scale_ == 1.0f ? u : nn::Scale(u, inner_scale_)), action_scale_);
}

nn::Matrix PolicyNet::Execute(const nn::Matrix& u) const {
  if (box_centre_.size() > 0) return SquashAbout(u, box_centre_, box_half_);
  return Squash(u, action_scale_, inner_scale_);
}

nn::Matrix PolicyNet::SquashBox(const nn::Matrix& u, const nn::Vector& low,
                                const nn::Vector& high) {
  return SquashAbout(u, 0.5f * (low + high), 0.5f * (high - low));
}

nn::Matrix PolicyNet::SquashAbout(const nn::Matrix& u, const nn::Vector& c, const nn::Vector& h) {
  return ((((u.colwise() - c).array().colwise() / h.array()).tanh().colwise() * h.array())
              .matrix()
              .colwise() +
          c);
}

nn::Matrix PolicyNet::Squash(const nn::Matrix& u, float scale, float inner_scale) {
  // The reference's squash keeps Eigen's vectorised tanh (the bits from before the option).
  if (inner_scale == 1.0f) return (u.array().tanh() * scale).matrix();
  nn::Matrix z(u.rows(), u.cols());
  for (Eigen::Index i = 0; i < u.size(); ++i) z(i) = scale * std::tanh(inner_scale * u(i));
  return z;
}

nn::Vector PolicyNet::Act(std::span<const float> obs, nn::Rng* rng, bool deterministic,
                          float temperature) {
  nn::Matrix o = Eigen::Map<const nn::Matrix>(obs.data(), static_cast<Eigen::Index>(obs.size()), 1);
  return Act(o, rng, deterministic, temperature).col(0);
}

nn::Vector PolicyNet::ActWithPrior(SkillPriorNet* prior, std::span<const float> obs, nn::Rng* rng,
                                   bool deterministic, float temperature) const {
  const nn::Matrix o =
      Eigen::Map<const nn::Matrix>(obs.data(), static_cast<Eigen::Index>(obs.size()), 1);
  nn::Matrix u;
  if (prior == nullptr) {
    u = deterministic ? nn::Matrix::Zero(action_dim_, 1)
                      : nn::Matrix(temperature * rng->NormalMatrix(action_dim_, 1));
  } else {
    nn::Tape tape;
    model::PriorDistribution d =
        prior->Forward(tape, tape.Constant(PriorInput(o)), /*training=*/false);
    u = deterministic ? d.Mode() : d.SampleAtTemperature(tape, rng, temperature);
  }
  return Execute(u).col(0);
}

}  // namespace spirl::model
