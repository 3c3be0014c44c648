#include "common/net/protocol.h"

namespace spirl::net {

std::string BodyName(const proto::Message& message) {
  switch (message.body_case()) {
    case proto::Message::kHello:
      return "hello";
    case proto::Message::kHelloReply:
      return "hello_reply";
    case proto::Message::kInsert:
      return "insert";
    case proto::Message::kInsertAck:
      return "insert_ack";
    case proto::Message::kSampleRequest:
      return "sample_request";
    case proto::Message::kSampleBatch:
      return "sample_batch";
    case proto::Message::kSnapshot:
      return "snapshot";
    case proto::Message::kSnapshotRequest:
      return "snapshot_request";
    case proto::Message::kStatsRequest:
      return "stats_request";
    case proto::Message::kStats:
      return "stats";
    case proto::Message::kError:
      return "error";
    case proto::Message::BODY_NOT_SET:
      break;
  }
  return "empty";
}

proto::Message MakeHello(proto::Role role, const std::string& client_id, const proto::EnvSpec& env,
                         const std::string& config_fingerprint) {
  proto::Message m;
  proto::Hello* hello = m.mutable_hello();
  hello->set_protocol_version(kProtocolVersion);
  hello->set_role(role);
  hello->set_client_id(client_id);
  *hello->mutable_env() = env;
  hello->set_config_fingerprint(config_fingerprint);
  return m;
}

proto::Message MakeError(const std::string& reason, const std::string& code, uint64_t sequence,
                         uint64_t request_id) {
  proto::Message m;
  proto::Error* e = m.mutable_error();
  e->set_reason(reason);
  e->set_code(code);
  e->set_sequence(sequence);
  e->set_request_id(request_id);
  return m;
}

bool IsTransientErrorCode(const std::string& code) {
  return code == "busy" || code == "over_budget" || code == "over_credit";
}

}  // namespace spirl::net
