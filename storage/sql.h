#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

// The SQL the repositories run, on either back end (SQLite, PostgreSQL). The repositories write
// one dialect: parameters as ?1, ?2, ... (PostgreSQL's adapter reads them as $1, $2, ...), results
// as text, integers, doubles and blobs, INSERT ... RETURNING for new ids, and no booleans in a
// result (CASE ... THEN 1 ELSE 0). Failures throw grasp::Error, translated by each adapter.
namespace grasp::sql {

// One statement of one connection, with 1-based parameters; implemented by each back end.
class Cursor {
 public:
  virtual ~Cursor() = default;
  virtual void bind_text(int index, std::string_view text) = 0;
  virtual void bind_int(int index, std::int64_t value) = 0;
  virtual void bind_double(int index, double value) = 0;
  virtual void bind_blob(int index, std::string_view bytes) = 0;
  virtual void bind_null(int index) = 0;
  // True while there is a row to read; false when done. The first call runs the statement.
  virtual bool step() = 0;
  virtual std::string column_text(int index) const = 0;
  virtual std::int64_t column_int(int index) const = 0;
  virtual double column_double(int index) const = 0;
  virtual std::string column_blob(int index) const = 0;
  virtual bool column_is_null(int index) const = 0;
  // Ready to run again, bindings cleared.
  virtual void reset() = 0;
};

// An open connection. Not thread-safe: one caller at a time (StoreConnection serializes them).
class Database {
 public:
  virtual ~Database() = default;
  virtual std::unique_ptr<Cursor> prepare(std::string_view sql) = 0;
  // One or more statements, no parameters, no results (migrations).
  virtual void execute(const std::string& sql) = 0;
  // Starts a transaction that writes: it holds the database's one write lock from its first
  // statement (SQLite's BEGIN IMMEDIATE; on PostgreSQL a transaction-scoped advisory lock that
  // every writer of every replica takes), so check-then-write inside it cannot race.
  virtual void begin_write() = 0;
  virtual void commit() = 0;
  virtual void rollback() noexcept = 0;
  // The schema version stored in the database (0 when new) and its update, inside a transaction.
  virtual int schema_version() = 0;
  virtual void set_schema_version(int version) = 0;
  // A number that changes whenever the database may have changed since it was last asked: this
  // connection's own writes, or another connection's commit. Cheap for own writes; asking about
  // others may cost a round trip, so callers ask it at most every few milliseconds.
  virtual std::int64_t own_changes() const = 0;
  virtual std::int64_t others_changes() = 0;
  // Like others_changes(), for one table: what another server changed in it.
  virtual std::int64_t others_changes_of(std::string_view table) = 0;
  // A lock named by `key` that this connection holds until unlock_session() or until it closes
  // (a server that dies lets go of it); false when another connection holds it.
  virtual bool try_lock_session(std::int64_t key) = 0;
  virtual void unlock_session(std::int64_t key) noexcept = 0;
};

// A statement of `db`, used as sqlite::Statement was: bind, step or run, read columns, reset.
class Statement {
 public:
  Statement(Database& db, std::string_view sql) : cursor_(db.prepare(sql)) {}
  Statement& bind(int index, std::string_view text) {
    cursor_->bind_text(index, text);
    return *this;
  }
  Statement& bind(int index, const std::string& text) {
    return bind(index, std::string_view(text));
  }
  Statement& bind(int index, const char* text) { return bind(index, std::string_view(text)); }
  Statement& bind(int index, std::int64_t value) {
    cursor_->bind_int(index, value);
    return *this;
  }
  Statement& bind(int index, double value) {
    cursor_->bind_double(index, value);
    return *this;
  }
  Statement& bind_blob(int index, std::string_view bytes) {
    cursor_->bind_blob(index, bytes);
    return *this;
  }
  Statement& bind_null(int index) {
    cursor_->bind_null(index);
    return *this;
  }
  bool step() { return cursor_->step(); }
  // step() that expects no rows (INSERT, UPDATE, DELETE).
  void run() {
    while (step()) {
    }
  }
  std::string column_text(int index) const { return cursor_->column_text(index); }
  std::int64_t column_int(int index) const { return cursor_->column_int(index); }
  double column_double(int index) const { return cursor_->column_double(index); }
  std::string column_blob(int index) const { return cursor_->column_blob(index); }
  bool column_is_null(int index) const { return cursor_->column_is_null(index); }
  void reset() { cursor_->reset(); }

 private:
  std::unique_ptr<Cursor> cursor_;
};

// begin_write() on construction; rolls back in the destructor unless commit() ran.
class Transaction {
 public:
  explicit Transaction(Database& db) : db_(db) { db_.begin_write(); }
  ~Transaction() {
    if (!done_) db_.rollback();
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    db_.commit();
    done_ = true;
  }

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace grasp::sql
