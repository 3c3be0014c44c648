#include "replay/table/table.h"

#include <sstream>
#include <utility>

namespace spirl::replay {

Status TableOptions::Validate() const {
  if (capacity < 1) {
    return InvalidArgumentError("table '" + name + "': capacity must be >= 1, got " +
                                std::to_string(capacity));
  }
  SPIRL_RETURN_IF_ERROR(rate_limiter.Validate().WithContext("table '" + name + "'"));
  if (capacity < rate_limiter.min_size_to_sample) {
    return InvalidArgumentError("table '" + name + "': capacity " + std::to_string(capacity) +
                                " is below the rate limiter's min_size_to_sample " +
                                std::to_string(rate_limiter.min_size_to_sample) +
                                ", so sampling could never start");
  }
  return OkStatus();
}

StatusOr<std::unique_ptr<Table>> Table::Create(TableOptions options,
                                               std::unique_ptr<ItemSelector> sampler,
                                               std::unique_ptr<ItemSelector> remover) {
  SPIRL_RETURN_IF_ERROR(options.Validate());
  SPIRL_CHECK(sampler != nullptr && remover != nullptr, "Table needs a sampler and a remover");
  return std::unique_ptr<Table>(
      new Table(std::move(options), std::move(sampler), std::move(remover)));
}

Table::Table(TableOptions options, std::unique_ptr<ItemSelector> sampler,
             std::unique_ptr<ItemSelector> remover)
    : options_(std::move(options)),
      sampler_(std::move(sampler)),
      remover_(std::move(remover)),
      rate_limiter_(options_.rate_limiter),
      rng_(options_.seed) {
  stats_.capacity = options_.capacity;
  items_.reserve(static_cast<size_t>(options_.capacity));
}

StatusOr<Key> Table::Insert(std::string payload, double priority, Deadline deadline) {
  SPIRL_RETURN_IF_ERROR(Named(ValidatePriority(priority)));
  // Allocate outside the lock.
  auto shared = std::make_shared<const std::string>(std::move(payload));
  MutexLock lock(&mu_);
  if (closed_) return ClosedErrorLocked();
  Status status = rate_limiter_.AwaitCanInsert(lock, deadline);
  if (!status.ok()) return closed_ ? ClosedErrorLocked() : Named(status);
  return InsertLocked(std::move(shared), priority);
}

Status Table::InsertBatch(std::span<const std::shared_ptr<const std::string>> payloads,
                          double priority, Deadline deadline, std::vector<Key>* keys) {
  SPIRL_RETURN_IF_ERROR(Named(ValidatePriority(priority)));
  SPIRL_CHECK(keys->size() <= payloads.size(), "InsertBatch: more keys than payloads");
  MutexLock lock(&mu_);
  if (closed_) return ClosedErrorLocked();
  while (keys->size() < payloads.size()) {
    Status status = rate_limiter_.AwaitCanInsert(lock, deadline);
    if (!status.ok()) return closed_ ? ClosedErrorLocked() : Named(status);
    while (keys->size() < payloads.size() && rate_limiter_.CanInsert(1)) {
      SPIRL_ASSIGN_OR_RETURN(const Key key, InsertLocked(payloads[keys->size()], priority));
      keys->push_back(key);
    }
  }
  return OkStatus();
}

StatusOr<Key> Table::InsertLocked(std::shared_ptr<const std::string> payload, double priority) {
  const Key key = next_key_;
  // The sampler is the selector that can reject a valid priority (priority^alpha overflow);
  // ask it first so a rejected insert changes nothing. (Only a prioritized remover could
  // still reject, after the eviction.)
  SPIRL_RETURN_IF_ERROR(Named(sampler_->Insert(key, priority)));
  if (static_cast<int64_t>(items_.size()) >= options_.capacity) EvictLocked();
  Status status = remover_->Insert(key, priority);
  if (!status.ok()) {
    SPIRL_CHECK(sampler_->Delete(key).ok(), "sampler lost a key it just accepted");
    return Named(status);
  }
  items_.emplace(key, Item{std::move(payload), priority, 0});
  ++next_key_;
  ++stats_.inserts;
  rate_limiter_.Insert(1);
  return key;
}

void Table::EvictLocked() {
  // The new key is not in the remover yet, so the remover picks an older item.
  const Key victim = remover_->Sample(&rng_).key;
  DeleteLocked(victim);
  ++stats_.evictions;
}

void Table::DeleteLocked(Key key) {
  SPIRL_CHECK(sampler_->Delete(key).ok(), "table item missing from its sampler");
  SPIRL_CHECK(remover_->Delete(key).ok(), "table item missing from its remover");
  SPIRL_CHECK(items_.erase(key) == 1, "selector key missing from the table's items");
  rate_limiter_.Delete(1);
}

StatusOr<std::vector<SampledItem>> Table::Sample(int64_t num_items, Deadline deadline) {
  if (num_items < 1) {
    return InvalidArgumentError("table '" + name() + "': Sample needs num_items >= 1, got " +
                                std::to_string(num_items));
  }
  std::vector<SampledItem> out;
  out.reserve(static_cast<size_t>(num_items));
  MutexLock lock(&mu_);
  if (closed_) return ClosedErrorLocked();
  while (static_cast<int64_t>(out.size()) < num_items) {
    Status status = rate_limiter_.AwaitCanSample(lock, deadline);
    if (!status.ok()) {
      if (closed_) return ClosedErrorLocked();
      return status.WithContext("table '" + name() + "': drew " + std::to_string(out.size()) +
                                " of " + std::to_string(num_items) + " items");
    }
    const int64_t count = rate_limiter_.MaxSamplesNow(num_items - static_cast<int64_t>(out.size()));
    SampleLocked(count, &out);
  }
  return out;
}

void Table::SampleLocked(int64_t count, std::vector<SampledItem>* out) {
  const int64_t size = static_cast<int64_t>(items_.size());
  for (int64_t i = 0; i < count; ++i) {
    const KeyWithProbability chosen = sampler_->Sample(&rng_);
    auto it = items_.find(chosen.key);
    SPIRL_CHECK(it != items_.end(), "sampler chose a key the table does not hold");
    Item& item = it->second;
    ++item.times_sampled;
    out->push_back(SampledItem{chosen.key, item.payload, chosen.probability, size, item.priority,
                               item.times_sampled});
  }
  stats_.samples += count;
  rate_limiter_.Sample(count);
}

StatusOr<int64_t> Table::UpdatePriorities(std::span<const KeyPriority> updates) {
  for (const KeyPriority& update : updates) {
    const Status valid = ValidatePriority(update.priority);
    if (!valid.ok()) {
      return valid.WithContext("table '" + name() + "': key " + std::to_string(update.key));
    }
  }
  MutexLock lock(&mu_);
  if (closed_) return ClosedErrorLocked();
  int64_t applied = 0;
  for (const KeyPriority& update : updates) {
    auto it = items_.find(update.key);
    if (it == items_.end()) continue;
    SPIRL_RETURN_IF_ERROR(Named(sampler_->Update(update.key, update.priority)));
    SPIRL_CHECK(remover_->Update(update.key, update.priority).ok(),
                "table item missing from its remover");
    it->second.priority = update.priority;
    ++applied;
  }
  stats_.updates += applied;
  return applied;
}

void Table::Close() {
  MutexLock lock(&mu_);
  closed_ = true;
  rate_limiter_.Cancel();
}

bool Table::closed() const {
  MutexLock lock(&mu_);
  return closed_;
}

int64_t Table::size() const {
  MutexLock lock(&mu_);
  return static_cast<int64_t>(items_.size());
}

TableStats Table::stats() const {
  MutexLock lock(&mu_);
  TableStats stats = stats_;
  stats.size = static_cast<int64_t>(items_.size());
  stats.waiting_inserts = rate_limiter_.waiting_inserts();
  stats.waiting_samples = rate_limiter_.waiting_samples();
  return stats;
}

std::string Table::DebugString() const {
  MutexLock lock(&mu_);
  std::ostringstream out;
  out << "Table(name=" << options_.name << ", capacity=" << options_.capacity
      << ", size=" << items_.size() << ", sampler=" << sampler_->DebugString()
      << ", remover=" << remover_->DebugString() << ", rate_limiter={"
      << rate_limiter_.DebugString() << "}" << (closed_ ? ", closed" : "") << ")";
  return out.str();
}

Status Table::Named(const Status& status) const {
  return status.ok() ? status : status.WithContext("table '" + options_.name + "'");
}

Status Table::ClosedErrorLocked() const {
  return CancelledError("table '" + options_.name + "' is closed");
}

}  // namespace spirl::replay
