#pragma once
// The wire protocol's version and small helpers shared by every daemon (docs/protocol.md).

#include <cstdint>
#include <string>

#include "proto/service.pb.h"

namespace spirl::net {

// Bumped on any incompatible change to proto/service.proto's messages or their meaning.
inline constexpr uint32_t kProtocolVersion = 1;

// "hello", "insert", ... : the name of the message's body, for logs and rejection stats.
std::string BodyName(const proto::Message& message);

// A Hello for this build's protocol version.
proto::Message MakeHello(proto::Role role, const std::string& client_id, const proto::EnvSpec& env,
                         const std::string& config_fingerprint);

// An Error message with `reason` (for people) and `code` (the Stats.rejected key, for
// programs); `sequence` / `request_id` name the insert or sample request it refuses (0: none).
proto::Message MakeError(const std::string& reason, const std::string& code = "",
                         uint64_t sequence = 0, uint64_t request_id = 0);

// Error codes a client may retry after a pause (the server refused for load, not for the data).
bool IsTransientErrorCode(const std::string& code);

}  // namespace spirl::net
