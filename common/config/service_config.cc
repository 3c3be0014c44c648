#include "common/config/service_config.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <cstdio>

#include "common/config/config_errors.h"
#include "common/config/text_config.h"
#include "common/config/train_config.h"

namespace spirl::config {
namespace {

void DefaultString(std::string* field, const char* value) {
  if (field->empty()) *field = value;
}

std::string DeterministicBytes(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::io::StringOutputStream stream(&out);
  google::protobuf::io::CodedOutputStream coded(&stream);
  coded.SetSerializationDeterministic(true);
  m.SerializeToCodedStream(&coded);
  coded.Trim();
  return out;
}

uint64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

Status ValidateServiceConfig(proto::ServiceConfig* c) {
  ConfigErrors errors;
  if (Status s = ValidateTrainConfig(c->mutable_train()); !s.ok()) errors.Add("train", s.message());
  if (c->train().bootstrap_at_time_limit()) {
    errors.Add("train.bootstrap_at_time_limit",
               "is for `spirl train` only: the service's actors store done as the episode ends");
  }
  const proto::TrainConfig& t = c->train();

  proto::ReplayServiceConfig* r = c->mutable_replay();
  DefaultString(r->mutable_bind(), kDefaultReplayEndpoint);
  DefaultString(r->mutable_sampler(), "uniform");
  if (r->priority_exponent() == 0) r->set_priority_exponent(0.6);
  if (r->samples_per_insert() == 0) {
    r->set_samples_per_insert(static_cast<double>(t.agent().batch_size()) *
                              t.updates_per_transition());
  }
  if (r->error_buffer() == 0) r->set_error_buffer(100.0 * r->samples_per_insert());
  if (r->min_size_to_sample() == 0) r->set_min_size_to_sample(t.warmup_transitions());
  if (r->credits() == 0) r->set_credits(8);
  if (r->checkpoint_every_s() == 0) r->set_checkpoint_every_s(30);
  if (r->max_message_bytes() == 0) r->set_max_message_bytes(64u << 20);
  if (!r->has_session_idle_timeout_s()) r->set_session_idle_timeout_s(300);
  if (!r->has_durable_acks()) r->set_durable_acks(true);
  if (r->max_pending_samples() == 0) r->set_max_pending_samples(64);
  ConfigErrors re = errors.Nested("replay");
  re.RequireOneOf("sampler", r->sampler(), {"uniform", "prioritized"});
  re.RequirePositive("samples_per_insert", r->samples_per_insert());
  if (r->error_buffer() < (r->samples_per_insert() + 1) / 2) {
    re.Add(
        "error_buffer",
        "must be >= (samples_per_insert + 1) / 2 so inserts and samples cannot block each other");
  }
  if (r->min_size_to_sample() > t.replay_capacity()) {
    re.Add("min_size_to_sample", "exceeds train.replay_capacity; sampling could never start");
  }
  re.RequireInRange<uint32_t>("credits", r->credits(), 1, 1024);
  re.RequireInRange<uint32_t>("max_message_bytes", r->max_message_bytes(), 1024, 1u << 30);
  re.RequireInRange<uint32_t>("max_pending_samples", r->max_pending_samples(), 1, 1 << 16);
  if (r->max_queued_bytes() != 0 && r->max_queued_bytes() < (1u << 20)) {
    re.Add("max_queued_bytes", "must be at least 1 MiB (or 0 for the machine-sized default)");
  }
  if (r->has_env_spec() && (r->env_spec().obs_dim() == 0 || r->env_spec().action_dim() == 0)) {
    re.Add("env_spec", "needs obs_dim and action_dim (and horizon; 1 for flat methods)");
  }

  proto::LearnerServiceConfig* l = c->mutable_learner();
  DefaultString(l->mutable_replay(), kDefaultReplayEndpoint);
  DefaultString(l->mutable_params_bind(), kDefaultParamsEndpoint);
  DefaultString(l->mutable_snapshot_bind(), kDefaultSnapshotEndpoint);
  if (l->publish_every() == 0) l->set_publish_every(50);
  if (l->prefetch() == 0) l->set_prefetch(4);
  if (l->checkpoint_every() == 0) l->set_checkpoint_every(2000);
  errors.Nested("learner").RequireInRange<uint32_t>("prefetch", l->prefetch(), 1, 64);

  proto::ActorServiceConfig* a = c->mutable_actor();
  DefaultString(a->mutable_replay(), kDefaultReplayEndpoint);
  DefaultString(a->mutable_params(), kDefaultParamsEndpoint);
  DefaultString(a->mutable_snapshot(), kDefaultSnapshotEndpoint);
  if (a->envs() == 0) a->set_envs(16);
  if (a->batch_transitions() == 0) a->set_batch_transitions(32);
  if (a->max_pending_batches() == 0) a->set_max_pending_batches(256);
  if (a->resend_window() == 0) a->set_resend_window(1024);
  if (a->eval_episodes() == 0) a->set_eval_episodes(t.eval_episodes());
  if (a->eval_every_updates() == 0) a->set_eval_every_updates(500);
  ConfigErrors ae = errors.Nested("actor");
  ae.RequireInRange<uint32_t>("envs", a->envs(), 1, 4096);
  ae.RequireInRange<uint32_t>("batch_transitions", a->batch_transitions(), 1, 65536);
  ae.RequireInRange<uint32_t>("max_pending_batches", a->max_pending_batches(), 1, 1 << 20);

  const proto::SecurityConfig& sec = c->security();
  ConfigErrors se = errors.Nested("security");
  if (!sec.server_key().empty() && sec.authorized_clients().empty()) {
    se.Add("authorized_clients",
           "is required with server_key (the directory of clients' .pub files)");
  }
  if (sec.client_key().empty() != sec.server_public_key().empty()) {
    se.Add(sec.client_key().empty() ? "client_key" : "server_public_key",
           "client_key and server_public_key go together");
  }

  proto::LaunchConfig* launch = c->mutable_launch();
  if (launch->actors() == 0) launch->set_actors(2);
  if (launch->max_restarts() == 0) launch->set_max_restarts(5);
  errors.Nested("launch").RequireInRange<uint32_t>("actors", launch->actors(), 1, 256);
  return errors.ToStatus();
}

StatusOr<proto::ServiceConfig> LoadServiceConfig(const std::string& path) {
  return LoadAndValidateTextConfig<proto::ServiceConfig>(path, ValidateServiceConfig);
}

std::string ConfigFingerprint(const proto::ServiceConfig& config) {
  proto::ServiceConfig meaning;
  // The task of its domain and the domain name. The block-stacking and kitchen fields are
  // copied only when set, so a maze config's fingerprint is what it was before they existed.
  if (config.train().has_block_stack()) {
    *meaning.mutable_train()->mutable_block_stack() = config.train().block_stack();
  } else if (config.train().has_kitchen()) {
    *meaning.mutable_train()->mutable_kitchen() = config.train().kitchen();
  } else {
    *meaning.mutable_train()->mutable_env() = config.train().env();
  }
  if (!config.train().domain().empty())
    meaning.mutable_train()->set_domain(config.train().domain());
  *meaning.mutable_train()->mutable_agent() = config.train().agent();
  meaning.mutable_train()->set_updates_per_transition(config.train().updates_per_transition());
  // The targets the actors assemble (set only past one step: 0 and 1 both mean one step, and
  // a one-step config's fingerprint is what it was before n-step targets existed).
  if (config.train().n_step_targets() > 1)
    meaning.mutable_train()->set_n_step_targets(config.train().n_step_targets());
  meaning.mutable_replay()->set_samples_per_insert(config.replay().samples_per_insert());
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx",
                static_cast<unsigned long long>(Fnv1a64(DeterministicBytes(meaning))));
  return hex;
}

}  // namespace spirl::config
