// Table::Snapshot and Table::Restore: the table's checkpoint support.
#include <algorithm>

#include "replay/table/table.h"

namespace spirl::replay {

TableSnapshot Table::Snapshot() const {
  TableSnapshot snapshot;
  {
    MutexLock lock(&mu_);
    snapshot.items.reserve(items_.size());
    for (const auto& [key, item] : items_) {
      snapshot.items.push_back({key, item.payload, item.priority, item.times_sampled});
    }
    snapshot.next_key = next_key_;
    snapshot.inserts = stats_.inserts;
    snapshot.samples = stats_.samples;
    snapshot.evictions = stats_.evictions;
    snapshot.updates = stats_.updates;
  }
  // Keys are assigned in insertion order, so ascending keys restore the FIFO order.
  std::sort(
      snapshot.items.begin(), snapshot.items.end(),
      [](const TableSnapshot::Item& a, const TableSnapshot::Item& b) { return a.key < b.key; });
  return snapshot;
}

Status Table::Restore(const TableSnapshot& snapshot) {
  const int64_t n = static_cast<int64_t>(snapshot.items.size());
  Key previous = 0;
  for (const TableSnapshot::Item& item : snapshot.items) {
    if (item.key <= previous || item.key >= snapshot.next_key) {
      return Named(InvalidArgumentError("snapshot key " + std::to_string(item.key) +
                                        " is not ascending or not below next_key " +
                                        std::to_string(snapshot.next_key)));
    }
    previous = item.key;
    if (item.payload == nullptr || item.times_sampled < 0) {
      return Named(InvalidArgumentError("snapshot item " + std::to_string(item.key) +
                                        " has no payload or a negative sample count"));
    }
    SPIRL_RETURN_IF_ERROR(Named(ValidatePriority(item.priority)));
  }
  if (n > options_.capacity) {
    return Named(InvalidArgumentError("snapshot holds " + std::to_string(n) +
                                      " items, more than the capacity " +
                                      std::to_string(options_.capacity)));
  }
  if (snapshot.inserts - snapshot.evictions != n || snapshot.evictions < 0 ||
      snapshot.samples < 0 || snapshot.updates < 0 ||
      static_cast<Key>(snapshot.inserts) + 1 != snapshot.next_key) {
    return Named(InvalidArgumentError(
        "snapshot counters contradict its items: inserts " + std::to_string(snapshot.inserts) +
        ", evictions " + std::to_string(snapshot.evictions) + ", items " + std::to_string(n) +
        ", next_key " + std::to_string(snapshot.next_key)));
  }
  MutexLock lock(&mu_);
  if (closed_) return ClosedErrorLocked();
  if (stats_.inserts != 0 || next_key_ != 1) {
    return Named(FailedPreconditionError("Restore needs a table that has had no inserts"));
  }
  for (const TableSnapshot::Item& item : snapshot.items) {
    Status status = sampler_->Insert(item.key, item.priority);
    if (status.ok()) status = remover_->Insert(item.key, item.priority);
    if (!status.ok()) {
      sampler_->Clear();
      remover_->Clear();
      items_.clear();
      return Named(status);
    }
    items_.emplace(item.key, Item{item.payload, item.priority, item.times_sampled});
  }
  next_key_ = snapshot.next_key;
  stats_.inserts = snapshot.inserts;
  stats_.samples = snapshot.samples;
  stats_.evictions = snapshot.evictions;
  stats_.updates = snapshot.updates;
  rate_limiter_.RestoreCounters(snapshot.inserts, snapshot.samples, snapshot.evictions);
  return OkStatus();
}

}  // namespace spirl::replay
