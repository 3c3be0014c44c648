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

// An Error message with `reason`.
proto::Message MakeError(const std::string& reason);

}  // namespace spirl::net
