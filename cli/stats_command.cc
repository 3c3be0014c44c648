// `spirl stats ENDPOINT`: asks a replay server for its Stats (no handshake needed) and prints
// them as one JSON line: a health check and a progress probe for scripts and containers.

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "common/net/curve_keys.h"
#include "common/net/socket.h"

namespace spirl::cli {
namespace {

struct StatsFlags {
  std::string endpoint, client_key, server_public_key;
  int timeout_ms = 5000;
};

int RunStats(const StatsFlags& flags) {
  net::SocketOptions options;
  if (!flags.client_key.empty()) {
    auto keys = net::ReadCurveKeyFile(flags.client_key);
    auto server = net::ReadCurvePublicKey(flags.server_public_key);
    if (!keys.ok() || !server.ok()) {
      std::fprintf(stderr, "spirl stats: %s\n",
                   (keys.ok() ? server.status() : keys.status()).ToString().c_str());
      return kExitUsage;
    }
    options.curve_public_key = keys->public_key;
    options.curve_secret_key = keys->secret_key;
    options.curve_server_key = *server;
  }
  net::Socket socket(zmq::socket_type::dealer, options);
  if (Status s = socket.Connect(flags.endpoint); !s.ok()) {
    std::fprintf(stderr, "spirl stats: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  proto::Message request;
  request.mutable_stats_request();
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(flags.timeout_ms);
  if (Status s = socket.Send(request, {}, /*dont_wait=*/false); !s.ok()) {
    std::fprintf(stderr, "spirl stats: %s\n", s.ToString().c_str());
    return kExitFailure;
  }
  while (std::chrono::steady_clock::now() < deadline) {
    auto reply = socket.Receive(std::chrono::milliseconds(100));
    if (!reply || !reply->status.ok() || !reply->message.has_stats()) continue;
    std::string json;
    google::protobuf::util::JsonPrintOptions print;
    print.always_print_primitive_fields = true;
    (void)google::protobuf::util::MessageToJsonString(reply->message.stats(), &json, print);
    std::printf("%s\n", json.c_str());
    return kExitOk;
  }
  std::fprintf(stderr, "spirl stats: no answer from %s within %d ms\n", flags.endpoint.c_str(),
               flags.timeout_ms);
  return kExitFailure;
}

}  // namespace

SPIRL_REGISTER_COMMAND(stats, "stats",
                       "Print a replay server's stats as JSON (a health and progress probe)", 56,
                       [](CLI::App* app) {
                         auto flags = std::make_shared<StatsFlags>();
                         app->add_option("endpoint", flags->endpoint,
                                         "The replay's endpoint, e.g. tcp://127.0.0.1:7460")
                             ->required();
                         app->add_option("--timeout-ms", flags->timeout_ms,
                                         "How long to wait for the answer (default 5000)");
                         app->add_option("--client-key", flags->client_key,
                                         "This client's key file, when the replay uses CURVE");
                         app->add_option("--server-public-key", flags->server_public_key,
                                         "The servers' .pub file, with --client-key");
                         return std::function<int()>([flags] { return RunStats(*flags); });
                       });

}  // namespace spirl::cli
