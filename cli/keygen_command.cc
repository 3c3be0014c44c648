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
#include "common/net/curve_keys.h"

namespace spirl::cli {
namespace {

struct KeygenFlags {
  std::string out = "keys";
  std::vector<std::string> names;
  bool force = false;
};

int RunKeygen(const KeygenFlags& flags) {
  std::error_code ec;
  std::filesystem::create_directories(flags.out, ec);
  if (ec) {
    std::fprintf(stderr, "spirl keygen: cannot create %s: %s\n", flags.out.c_str(), ec.message().c_str());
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
    std::printf("%s/%s.key (private) and %s.pub (public: %s)\n", flags.out.c_str(), name.c_str(), name.c_str(),
                pair->public_key.c_str());
  }
  return kExitOk;
}

}  // namespace

SPIRL_REGISTER_COMMAND(keygen, "keygen", "Make CURVE key pairs for the service's encryption and authentication", 55,
                       [](CLI::App* app) {
  auto flags = std::make_shared<KeygenFlags>();
  app->add_option("names", flags->names, "Key names, e.g. server actor-0 actor-1 evaluator learner")->required();
  app->add_option("--out", flags->out, "Directory for NAME.key and NAME.pub (default: keys)");
  app->add_flag("--force", flags->force, "Replace existing key files");
  app->footer(
      "Then, in the service config: security { server_key: \"keys/server.key\" authorized_clients: \"keys/clients\"\n"
      "client_key: \"keys/actor-0.key\" server_public_key: \"keys/server.pub\" } (copy the clients' .pub files\n"
      "into keys/clients). Servers accept only those clients; others can neither insert nor read parameters.");
  return std::function<int()>([flags] { return RunKeygen(*flags); });
});

}  // namespace spirl::cli
