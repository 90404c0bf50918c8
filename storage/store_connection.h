#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "sql.h"

namespace grasp {

// One database, opened once and shared by the repositories that live in it, so a write that spans
// them (an annotation and its object's counts) is one transaction. Calls are serialized. The
// database is an SQLite file, or a PostgreSQL server that several replicas share.
class StoreConnection {
 public:
  struct Options {
    bool seed = true;  // fill a newly created database with seed_affordances()
  };

  // Opens `location` and migrates it to the current schema. A postgresql:// (or postgres://) URL
  // is a PostgreSQL database; anything else the path of an SQLite file, created when missing
  // (":memory:" for a private in-memory database), in WAL mode with full fsync.
  StoreConnection(const std::string& location, Options options);
  explicit StoreConnection(const std::string& location) : StoreConnection(location, Options{}) {}

  // Runs f(database) while holding the connection.
  template <typename F>
  decltype(auto) with(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::forward<F>(f)(*db_);
  }

  // The schema version this build writes to an SQLite file (PRAGMA user_version).
  static int schema_version();
  // "ok", or SQLite's list of problems; an SQLite file's check (tests ask it after a crash).
  std::string integrity_check();

 private:
  std::mutex mutex_;
  std::unique_ptr<sql::Database> db_;
};

}  // namespace grasp
