#pragma once
// TableSnapshot: a table's contents and counters as plain data, the unit a checkpoint writer
// serialises and Table::Restore loads back (Table::Snapshot / Restore, table_snapshot.cc).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "replay/table/item_selector.h"

namespace spirl::replay {

// A consistent copy of a table's contents and counters. Payloads are shared with the table
// (immutable), so taking one copies pointers, not bytes.
// Threading: plain data, independent of the table once taken; serialise it on any thread
// while the table keeps serving.
struct TableSnapshot {
  struct Item {
    Key key = 0;
    std::shared_ptr<const std::string> payload;
    double priority = 0.0;
    int64_t times_sampled = 0;
  };
  std::vector<Item> items;  // ascending keys, i.e. insertion order
  Key next_key = 1;
  int64_t inserts = 0;  // rate limiter and stats counters
  int64_t samples = 0;
  int64_t evictions = 0;
  int64_t updates = 0;
};

}  // namespace spirl::replay
