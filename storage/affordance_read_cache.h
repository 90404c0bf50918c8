#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>

#include "affordance.h"
#include "sql.h"

namespace grasp {

// Objects as last read, so that repeated reads of one object (every recognition names one, every
// GET reads one) skip the database. Any change to the database empties it: a change made through
// this connection (own_changes: SQLite's total_changes), seen by the next read, or a commit by
// another connection or process (others_changes: SQLite's PRAGMA data_version, PostgreSQL's
// notifications), seen by every read that starts `recheck` or more after it.
// Every repository of the server shares one connection, so the server's own writes are always
// seen at once. Asking data_version costs a read transaction (8.5% of the server's CPU under a
// load of cached reads when asked on every one); within `recheck` it is not asked again.
// Used under the connection lock. Schema changes do not count as changes (total_changes ignores
// DDL): migrations run when the connection opens, before any read.
class AffordanceReadCache {
 public:
  using Entry = std::optional<ObjectAffordance>;  // nullopt: no object has that key
  using Clock = std::chrono::steady_clock;

  static constexpr Clock::duration kRecheck = std::chrono::milliseconds(2);
  explicit AffordanceReadCache(Clock::duration recheck = kRecheck) : recheck_(recheck) {}

  // The entry stored for `key`, or nullptr when there is none or the database changed since.
  const Entry* find(sql::Database& db, const std::string& key);
  // Stores what was read for `key` after find() missed; at kCapacity entries the cache starts over,
  // so names that match nothing cannot grow it without bound.
  void store(const std::string& key, Entry entry);

  static constexpr std::size_t kCapacity = 4096;

 private:
  struct Stamp {
    std::int64_t own_changes = -1;
    std::int64_t others_changes = -1;
    bool operator!=(const Stamp& other) const {
      return own_changes != other.own_changes || others_changes != other.others_changes;
    }
  };
  Clock::duration recheck_;
  Clock::time_point checked_;  // when others_changes was last asked
  Stamp stamp_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace grasp
