#include "common/net/client_roles.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <sstream>

#include "common/io/atomic_file.h"
#include "common/net/curve_keys.h"

namespace spirl::net {

std::string RoleWord(proto::Role role) {
  switch (role) {
    case proto::ACTOR:
      return "actor";
    case proto::LEARNER:
      return "learner";
    case proto::EVALUATOR:
      return "evaluator";
    case proto::OBSERVER:
      return "observer";
    default:
      return "unknown";
  }
}

StatusOr<std::set<proto::Role>> ParseRoles(const std::string& text) {
  std::string words = text;
  for (char& c : words) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(words);
  std::set<proto::Role> roles;
  for (std::string word; in >> word;) {
    bool known = false;
    for (proto::Role r : {proto::ACTOR, proto::LEARNER, proto::EVALUATOR, proto::OBSERVER}) {
      if (word == RoleWord(r)) {
        roles.insert(r);
        known = true;
      }
    }
    if (!known)
      return InvalidArgumentError("unknown role '" + word +
                                  "' (actor, learner, evaluator, observer)");
  }
  if (roles.empty())
    return InvalidArgumentError("no role listed (actor, learner, evaluator, observer)");
  return roles;
}

StatusOr<ClientRoles> ClientRoles::Load(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    return NotFoundError("no authorized-clients directory " + dir);
  ClientRoles result;
  result.enforced_ = true;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() != ".pub") continue;
    SPIRL_ASSIGN_OR_RETURN(std::string key, ReadCurvePublicKey(entry.path().string()));
    AuthorizedClient client;
    client.name = entry.path().stem().string();
    std::filesystem::path roles_file = entry.path();
    roles_file.replace_extension(".roles");
    if (std::filesystem::exists(roles_file, ec)) {
      SPIRL_ASSIGN_OR_RETURN(std::string text, io::ReadFile(roles_file.string()));
      StatusOr<std::set<proto::Role>> roles = ParseRoles(text);
      if (!roles.ok()) return roles.status().WithContext(roles_file.string());
      client.any_role = false;
      client.roles = *std::move(roles);
    } else {
      spdlog::warn("authorized key {} has no {} file: it may take any role", entry.path().string(),
                   roles_file.filename().string());
    }
    result.clients_[key] = std::move(client);
  }
  return result;
}

Status ClientRoles::Check(const std::string& key, proto::Role role) const {
  if (!enforced_) return OkStatus();
  auto it = clients_.find(key);
  if (it == clients_.end()) {
    return FailedPreconditionError("the connection's CURVE key is not in the allow-list");
  }
  const AuthorizedClient& c = it->second;
  if (c.any_role || c.roles.count(role) > 0) return OkStatus();
  std::string roles;
  for (proto::Role r : c.roles) roles += (roles.empty() ? "" : ",") + RoleWord(r);
  return FailedPreconditionError("key '" + c.name + "' may take the roles [" + roles + "], not " +
                                 RoleWord(role));
}

}  // namespace spirl::net
