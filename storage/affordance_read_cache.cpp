#include "affordance_read_cache.h"

#include <utility>

namespace grasp {

const AffordanceReadCache::Entry* AffordanceReadCache::find(sqlite::Database& db,
                                                            const std::string& key) {
  const Stamp now{db.total_changes(), db.data_version()};
  if (now != stamp_) {
    entries_.clear();
    stamp_ = now;
    return nullptr;
  }
  const auto it = entries_.find(key);
  return it == entries_.end() ? nullptr : &it->second;
}

void AffordanceReadCache::store(const std::string& key, Entry entry) {
  if (entries_.size() >= kCapacity) entries_.clear();
  entries_.insert_or_assign(key, std::move(entry));
}

}  // namespace grasp
