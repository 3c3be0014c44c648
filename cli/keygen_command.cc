// `spirl keygen --out DIR NAME...`: CURVE key pairs for the service (NAME.key private, NAME.pub
// public). Typically one "server" pair for the replay and learner, and one pair per client
// (actors, evaluator, learner), whose .pub files go into the servers' authorized_clients
// directory.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/command_registry.h"
#include "common/io/atomic_file.h"
#include "common/net/client_roles.h"
#include "common/net/curve_keys.h"

namespace spirl::cli {
namespace {

struct KeygenFlags {
  std::string out = "keys";
  std::vector<std::string> names;
  std::string roles;  // written to NAME.roles beside NAME.pub when set
  bool force = false;
};

int RunKeygen(const KeygenFlags& flags) {
  if (!flags.roles.empty()) {
    if (auto roles = net::ParseRoles(flags.roles); !roles.ok()) {
      std::fprintf(stderr, "spirl keygen: --roles: %s\n", roles.status().message().c_str());
      return kExitUsage;
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(flags.out, ec);
  if (ec) {
    std::fprintf(stderr, "spirl keygen: cannot create %s: %s\n", flags.out.c_str(),
                 ec.message().c_str());
    return kExitFailure;
  }
  for (const std::string& name : flags.names) {
    const std::string key = flags.out + "/" + name + ".key";
    if (!flags.force && std::filesystem::exists(key, ec)) {
      std::fprintf(stderr, "spirl keygen: %s exists (pass --force to replace it)\n", key.c_str());
      return kExitUsage;
    }
    auto pair = net::GenerateCurveKeyPair();
    Status s = pair.ok() ? net::WriteCurveKeyFiles(flags.out, name, *pair) : pair.status();
    if (!s.ok()) {
      std::fprintf(stderr, "spirl keygen: %s\n", s.ToString().c_str());
      return s.code() == StatusCode::kInvalidArgument ? kExitUsage : kExitFailure;
    }
    if (!flags.roles.empty()) {
      const std::string roles_file = flags.out + "/" + name + ".roles";
      if (Status w = io::WriteFileAtomically(roles_file, flags.roles + "\n"); !w.ok()) {
        std::fprintf(stderr, "spirl keygen: %s\n", w.ToString().c_str());
        return kExitFailure;
      }
    }
    std::printf("%s/%s.key (private) and %s.pub (public: %s)%s\n", flags.out.c_str(), name.c_str(),
                name.c_str(), pair->public_key.c_str(),
                flags.roles.empty() ? "" : (", " + name + ".roles: " + flags.roles).c_str());
  }
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(keygen, "keygen",
                       "Make CURVE key pairs for the service's encryption and authentication", 55,
                       [](CLI::App* app) {
                         auto flags = std::make_shared<KeygenFlags>();
                         app->add_option("names", flags->names,
                                         "Key names, e.g. server actor-0 actor-1 evaluator learner")
                             ->required();
                         app->add_option("--out", flags->out,
                                         "Directory for NAME.key and NAME.pub (default: keys)");
                         app->add_option("--roles", flags->roles,
                                         "Write NAME.roles beside NAME.pub: the roles this key may "
                                         "take at the replay, e.g. actor or "
                                         "learner,observer (copy it into authorized_clients with "
                                         "the .pub; without it a key may take any "
                                         "role)");
                         app->add_flag("--force", flags->force, "Replace existing key files");
                         app->footer(
                             "Then, in the service config: security { server_key: "
                             "\"keys/server.key\" authorized_clients: \"keys/clients\"\n"
                             "client_key: \"keys/actor-0.key\" server_public_key: "
                             "\"keys/server.pub\" } (copy the clients' .pub files\n"
                             "into keys/clients). Servers accept only those clients; others can "
                             "neither insert nor read parameters.");
                         return std::function<int()>([flags] { return RunKeygen(*flags); });
                       });

}  // namespace spirl::cli
