#include "affordance_read_cache.h"

#include <utility>

namespace grasp {

const AffordanceReadCache::Entry* AffordanceReadCache::find(sql::Database& db,
                                                            const std::string& key) {
  const std::int64_t own_changes = db.own_changes();
  const Clock::time_point now = Clock::now();
  if (own_changes != stamp_.own_changes || now - checked_ >= recheck_) {
    const Stamp current{own_changes, db.others_changes()};
    checked_ = now;
    if (current != stamp_) {
      entries_.clear();
      stamp_ = current;
      return nullptr;
    }
  }
  const auto it = entries_.find(key);
  return it == entries_.end() ? nullptr : &it->second;
}

void AffordanceReadCache::store(const std::string& key, Entry entry) {
  if (entries_.size() >= kCapacity) entries_.clear();
  entries_.insert_or_assign(key, std::move(entry));
}

}  // namespace grasp
