#include "common/net/endpoint_file.h"

#include <filesystem>
#include <thread>

#include "common/config/text_config.h"

namespace spirl::net {

Status WriteEndpointFile(const std::string& path, const proto::Endpoints& endpoints) {
  return config::SaveTextConfig(path, endpoints);
}

StatusOr<proto::Endpoints> WaitForEndpointFile(const std::string& path,
                                               std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) return config::LoadTextConfig<proto::Endpoints>(path);
    if (std::chrono::steady_clock::now() >= deadline) {
      return UnavailableError("no endpoint file " + path + " after " +
                              std::to_string(timeout.count()) + " ms");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::string ConnectableEndpoint(const std::string& bound) {
  const std::string wildcard = "tcp://0.0.0.0:";
  if (bound.rfind(wildcard, 0) == 0) return "tcp://127.0.0.1:" + bound.substr(wildcard.size());
  return bound;
}

}  // namespace spirl::net
