#pragma once
// The service's security policy applied to sockets: CURVE keys from proto::SecurityConfig,
// and the rule that nothing binds beyond this machine unencrypted unless asked to
// (security.insecure / --insecure).

#include <memory>
#include <string>

#include "common/net/socket.h"
#include "common/net/zap_authenticator.h"
#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::net {

// True for endpoints only this machine can reach: inproc://, ipc://, tcp://127.x.x.x,
// tcp://localhost, tcp://[::1].
bool IsLocalEndpoint(const std::string& endpoint);

// A server's socket options with CURVE when security.server_key is set (reads the key).
// Errors: the key file's.
Status ApplyServerSecurity(const proto::SecurityConfig& security, SocketOptions* options);
// A client's socket options with CURVE when security.client_key is set.
Status ApplyClientSecurity(const proto::SecurityConfig& security, SocketOptions* options);

// Copies the CURVE fields of `from` into `to` (the other options stay).
void CopyCurve(const SocketOptions& from, SocketOptions* to);

// FailedPrecondition naming the endpoint when it is not local, CURVE is off and
// security.insecure is not set.
Status CheckBindAllowed(const std::string& endpoint, const proto::SecurityConfig& security);

// Starts the process's authenticator when security.server_key is set (nullptr otherwise).
// Errors: LoadAuthorizedKeys' and ZapAuthenticator::Start's.
StatusOr<std::unique_ptr<ZapAuthenticator>> StartAuthenticator(
    const proto::SecurityConfig& security, zmq::context_t* context = nullptr);

}  // namespace spirl::net
