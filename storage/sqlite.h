#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sql.h"

// sqlite3.h stays out of headers: callers see only these wrappers.
struct sqlite3;
struct sqlite3_stmt;

namespace grasp::sqlite {

struct DatabaseCloser {
  void operator()(sqlite3* db) const;
};
struct StatementFinalizer {
  void operator()(sqlite3_stmt* statement) const;
};

// An open connection. Failures throw grasp::Error: busy or locked -> unavailable, full or
// read-only or I/O -> unavailable with SQLite's message, everything else -> internal.
// Not thread-safe: one caller at a time (StoreConnection serializes them).
class Database : public sql::Database {
 public:
  explicit Database(const std::string& path);
  std::unique_ptr<sql::Cursor> prepare(std::string_view sql) override;
  void execute(const std::string& sql) override;  // one or more statements, no results
  void begin_write() override { execute("BEGIN IMMEDIATE"); }
  void commit() override { execute("COMMIT"); }
  // A failed rollback leaves SQLite to roll back on close.
  void rollback() noexcept override;
  int schema_version() override { return user_version(); }
  void set_schema_version(int version) override { set_user_version(version); }
  // total_changes() and data_version().
  std::int64_t own_changes() const override { return total_changes(); }
  std::int64_t others_changes() override { return data_version(); }
  // One server serves an SQLite file: no other writes a table, no other takes a lock.
  std::int64_t others_changes_of(std::string_view) override { return 0; }
  bool try_lock_session(std::int64_t) override { return true; }
  void unlock_session(std::int64_t) noexcept override {}

  int user_version();
  void set_user_version(int version);
  // Rows changed by this connection's own statements since it opened.
  std::int64_t total_changes() const;
  // Changes when another connection (or process) has committed since the last call.
  std::int64_t data_version();
  // Makes `function` callable from this connection's SQL as name(text) -> text, deterministic
  // (migrations recompute stored name_key()s with it). NULL gives NULL; a throw fails the
  // statement.
  void define_function(const char* name, std::string (*function)(std::string_view));
  sqlite3* handle() const { return db_.get(); }

  // What PRAGMA quick_check found wrong with the file.
  struct Damage {
    bool not_a_database = false;  // SQLITE_NOTADB: no SQLite header, or an encrypted file
    std::string problems;         // SQLite's first few findings, one a line
  };
  // PRAGMA quick_check: nullopt when the file is sound. Corruption that stops the check itself
  // (SQLITE_CORRUPT, SQLITE_NOTADB) is damage too, not an exception. It reads every page, so it
  // costs about one read of the file.
  std::optional<Damage> quick_check();

 private:
  friend class Statement;
  using Prepared = std::unique_ptr<sqlite3_stmt, StatementFinalizer>;
  using Idle = std::vector<Prepared>;
  // A prepared statement for `sql`, an idle one when there is one (parsing the SQL was most of the
  // work of a small read), and where it goes back to (nullptr: nowhere, past the texts cached).
  std::pair<Prepared, Idle*> take(std::string_view sql);
  // Resets the statement, clears its bindings and keeps it in `idle` when there is room; the
  // room was reserved by take(), so a destructor can call this.
  static void give_back(Prepared statement, Idle* idle) noexcept;

  std::unique_ptr<sqlite3, DatabaseCloser> db_;
  // Idle statements by their SQL; declared after db_, so they are finalized before it closes. Map
  // nodes stay put as it grows, and none is erased, so an Idle* stays valid.
  std::unordered_map<std::string, Idle> idle_;
};

// A prepared statement with 1-based parameter binding; its SQL is compiled once per connection
// and reused (distinct SQL texts are few: they are written in the code).
class Statement {
 public:
  Statement(Database& db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& bind(int index, std::string_view text);
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, double value);
  Statement& bind_blob(int index, std::string_view bytes);
  Statement& bind_null(int index);
  // True while there is a row to read; false when done.
  bool step();
  // step() that expects no rows (INSERT, UPDATE, DELETE).
  void run();
  std::string column_text(int index) const;
  std::int64_t column_int(int index) const;
  double column_double(int index) const;
  std::string column_blob(int index) const;
  bool column_is_null(int index) const;
  void reset();

 private:
  Database& db_;
  Database::Prepared statement_;
  Database::Idle* idle_;
};

}  // namespace grasp::sqlite
