// libFuzzer target over every decode-and-validate path the replay applies to bytes from the
// network or the disk: protocol messages (insert batches validated against the spec, then
// stored as transition records and decoded back), transition records, replay checkpoints,
// insert log records and service configs. The first input byte picks the path. Built with
// -DSPIRL_FUZZ=ON and clang (libFuzzer + ASan + UBSan); .ci/run runs it for a bounded time over
// tests/fuzz/corpus/, which also keeps every crash found as a regression input.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "common/config/service_config.h"
#include "common/config/text_config.h"
#include "proto/service.pb.h"
#include "replay/server/insert_log.h"
#include "replay/server/insert_validation.h"
#include "replay/server/replay_checkpoint.h"
#include "replay/server/transition_record.h"

namespace {

using namespace spirl;

// Aborts (a finding) when `condition` fails: the round trip must be exact.
void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
    std::abort();
  }
}

proto::EnvSpec Spec() {
  proto::EnvSpec spec;
  spec.set_obs_dim(3);
  spec.set_action_dim(2);
  spec.set_horizon(10);
  return spec;
}

void FuzzMessage(std::string_view bytes) {
  proto::Message m;
  if (!m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) return;
  if (!m.has_insert()) return;
  const proto::EnvSpec spec = Spec();
  const replay::InsertCheck check = replay::ValidateInsertBatch(m.insert(), spec);
  if (!check.ok) {
    Require(!check.reason.empty() && !check.message.empty(), "a rejection names its reason");
    return;
  }
  // An accepted batch stores and decodes back exactly.
  for (uint32_t i = 0; i < m.insert().count(); ++i) {
    std::string record;
    replay::EncodeTransitionFromBatch(m.insert(), static_cast<int>(i), spec, &record);
    auto t = replay::DecodeTransition(record);
    Require(t.ok(), "an encoded record decodes");
    Require(t->obs.size() == spec.obs_dim() && t->action.size() == spec.action_dim(),
            "decoded sizes");
    Require(t->obs[0] == m.insert().obs(static_cast<int>(i * spec.obs_dim())), "decoded obs");
    Require(std::isfinite(t->reward), "stored rewards are finite");
    Require(t->discount ==
                (m.insert().discount_size() > 0 ? m.insert().discount(static_cast<int>(i)) : 0.0f),
            "decoded discount");
  }
}

void FuzzRecord(std::string_view bytes) {
  auto t = replay::DecodeTransition(bytes);
  if (!t.ok()) return;
  Require(replay::EncodeTransition(*t) == bytes, "a decoded record re-encodes to the same bytes");
}

void FuzzCheckpoint(std::string_view bytes) {
  auto c = replay::DecodeReplayCheckpoint(bytes);
  if (!c.ok()) return;
  auto again = replay::DecodeReplayCheckpoint(replay::EncodeReplayCheckpoint(*c));
  Require(again.ok() && again->table.items.size() == c->table.items.size(),
          "a checkpoint round-trips");
}

void FuzzInsertLogRecord(std::string_view bytes) {
  auto b = replay::DecodeLoggedBatch(bytes);
  if (!b.ok()) return;
  Require(replay::EncodeLoggedBatch(*b) == bytes,
          "a decoded insert log record re-encodes to the same bytes");
}

void FuzzConfig(std::string_view bytes) {
  auto c = config::ParseTextConfig<proto::ServiceConfig>(bytes, "<fuzz>");
  if (!c.ok()) return;
  proto::ServiceConfig config = *c;
  if (config::ValidateServiceConfig(&config).ok()) {
    Require(config.replay().samples_per_insert() > 0, "a valid config has a positive ratio");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 5) {
    case 0:
      FuzzMessage(rest);
      break;
    case 1:
      FuzzRecord(rest);
      break;
    case 2:
      FuzzCheckpoint(rest);
      break;
    case 3:
      FuzzConfig(rest);
      break;
    case 4:
      FuzzInsertLogRecord(rest);
      break;
  }
  return 0;
}
