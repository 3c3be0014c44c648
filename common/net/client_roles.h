#pragma once
// ClientRoles: which protocol roles each authorized CURVE key may take, read from the
// allow-list directory (security.authorized_clients). Beside NAME.pub, an optional
// NAME.roles file lists that key's roles (words separated by commas or white space:
// actor, learner, evaluator, observer; `spirl keygen --roles` writes it). A key without a
// .roles file may take any role (and the loader says so), as before roles existed.
// Threading: immutable after loading; read from any thread.

#include <map>
#include <set>
#include <string>

#include "common/status.h"
#include "proto/service.pb.h"

namespace spirl::net {

struct AuthorizedClient {
  std::string name;             // NAME of NAME.pub
  bool any_role = true;         // no NAME.roles file
  std::set<proto::Role> roles;  // when !any_role
};

class ClientRoles {
 public:
  ClientRoles() = default;  // no CURVE: every connection may take every role
  // Errors: NotFound for a missing directory; InvalidArgument naming a malformed .pub or a
  // .roles file with an unknown role or no role.
  static StatusOr<ClientRoles> Load(const std::string& dir);

  // OK when `key` (Z85, as ZAP approved it; empty without CURVE) may take `role`;
  // FailedPrecondition naming the key's file and its roles otherwise.
  Status Check(const std::string& key, proto::Role role) const;
  const std::map<std::string, AuthorizedClient>& clients() const { return clients_; }

 private:
  bool enforced_ = false;
  std::map<std::string, AuthorizedClient> clients_;  // by Z85 public key
};

// "actor" for proto::ACTOR, ... ("unknown" for ROLE_UNKNOWN).
std::string RoleWord(proto::Role role);
// Parses "actor,learner" (commas or white space). Errors: InvalidArgument naming the word.
StatusOr<std::set<proto::Role>> ParseRoles(const std::string& text);

}  // namespace spirl::net
