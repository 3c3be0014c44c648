#include "common/net/socket_security.h"

#include "common/net/curve_keys.h"

namespace spirl::net {

bool IsLocalEndpoint(const std::string& endpoint) {
  for (const char* prefix :
       {"inproc://", "ipc://", "tcp://127.", "tcp://localhost:", "tcp://[::1]:"}) {
    if (endpoint.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

Status ApplyServerSecurity(const proto::SecurityConfig& security, SocketOptions* options) {
  if (security.server_key().empty()) return OkStatus();
  SPIRL_ASSIGN_OR_RETURN(CurveKeyPair keys, ReadCurveKeyFile(security.server_key()));
  options->curve_server = true;
  options->curve_public_key = keys.public_key;
  options->curve_secret_key = keys.secret_key;
  return OkStatus();
}

Status ApplyClientSecurity(const proto::SecurityConfig& security, SocketOptions* options) {
  if (security.client_key().empty()) return OkStatus();
  SPIRL_ASSIGN_OR_RETURN(CurveKeyPair keys, ReadCurveKeyFile(security.client_key()));
  SPIRL_ASSIGN_OR_RETURN(options->curve_server_key,
                         ReadCurvePublicKey(security.server_public_key()));
  options->curve_public_key = keys.public_key;
  options->curve_secret_key = keys.secret_key;
  return OkStatus();
}

void CopyCurve(const SocketOptions& from, SocketOptions* to) {
  to->curve_server = from.curve_server;
  to->curve_public_key = from.curve_public_key;
  to->curve_secret_key = from.curve_secret_key;
  to->curve_server_key = from.curve_server_key;
}

Status CheckBindAllowed(const std::string& endpoint, const proto::SecurityConfig& security) {
  if (IsLocalEndpoint(endpoint) || !security.server_key().empty() || security.insecure())
    return OkStatus();
  return FailedPreconditionError(
      "refusing to bind " + endpoint +
      " beyond this machine without encryption: set security.server_key and "
      "security.authorized_clients (keys from `spirl keygen`), or pass --insecure");
}

StatusOr<std::unique_ptr<ZapAuthenticator>> StartAuthenticator(
    const proto::SecurityConfig& security, zmq::context_t* context) {
  if (security.server_key().empty()) return std::unique_ptr<ZapAuthenticator>();
  SPIRL_ASSIGN_OR_RETURN(std::set<std::string> allowed,
                         LoadAuthorizedKeys(security.authorized_clients()));
  return ZapAuthenticator::Start(std::move(allowed), context);
}

}  // namespace spirl::net
