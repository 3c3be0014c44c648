#pragma once
// Endpoint files: how a daemon that bound "tcp://host:*" tells its launcher (spirl run, the
// integration tests) which ports the OS gave it. The daemon writes proto::Endpoints in text
// format atomically once it listens; the launcher waits for the file with a deadline.

#include <chrono>
#include <string>

#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::net {

// Writes `endpoints` to `path` atomically.
Status WriteEndpointFile(const std::string& path, const proto::Endpoints& endpoints);

// Waits until `path` exists and parses, checking every 10 ms, for up to `timeout`.
// Errors: DeadlineExceeded-like Unavailable naming the path on timeout; InvalidArgument if
// the file exists but is malformed.
StatusOr<proto::Endpoints> WaitForEndpointFile(const std::string& path,
                                               std::chrono::milliseconds timeout);

// "tcp://0.0.0.0:7460" -> "tcp://127.0.0.1:7460": an address a local client can connect to
// (a wildcard bind is not connectable by name). Other endpoints are returned unchanged.
std::string ConnectableEndpoint(const std::string& bound);

}  // namespace spirl::net
