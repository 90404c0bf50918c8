#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>

#include "sql.h"

// libpq-fe.h stays out of headers: callers see only these wrappers.
struct pg_conn;

namespace grasp::postgres {

// Whether `location` names a PostgreSQL database (postgresql:// or postgres://) rather than a file.
bool is_url(std::string_view location);

// The SQL of the repositories' dialect (?1, ?2, ...) in PostgreSQL's ($1, $2, ...); a '?' inside
// a quoted string or identifier stays as it is.
std::string to_postgres_placeholders(std::string_view sql);

// The URL with its password replaced by "***", for messages and logs.
std::string redact_url(std::string_view url);

struct ConnectionCloser {
  void operator()(pg_conn* connection) const;
};

// One connection to a PostgreSQL server, as sql::Database. Statements are prepared once per SQL
// text and reused. The connection LISTENs on kChannel, which every table's trigger notifies on
// commit (postgres_migrations()), so others_changes() learns of another replica's writes without
// a round trip. A lost connection is reopened by the next call outside a transaction (its
// prepared statements and LISTEN renewed); calls while it is down fail as unavailable.
// Failures: the server unreachable, shutting down or out of resources, or a serialization
// failure -> unavailable; everything else -> internal, with the server's message.
class Database : public sql::Database {
 public:
  static constexpr const char* kChannel = "grasp_store";

  explicit Database(const std::string& url);
  ~Database() override;

  std::unique_ptr<sql::Cursor> prepare(std::string_view sql) override;
  void execute(const std::string& sql) override;
  void begin_write() override;
  void commit() override;
  void rollback() noexcept override;
  int schema_version() override;
  void set_schema_version(int version) override;
  std::int64_t own_changes() const override { return own_changes_; }
  std::int64_t others_changes() override;
  std::int64_t others_changes_of(std::string_view table) override;
  // pg_try_advisory_lock / pg_advisory_unlock, session-scoped.
  bool try_lock_session(std::int64_t key) override;
  void unlock_session(std::int64_t key) noexcept override;

  pg_conn* handle() const { return connection_.get(); }

 private:
  friend class PgCursor;
  // The statement's name on the server, preparing it on first use; empty past the texts kept.
  std::string prepared(std::string_view sql);
  // Reopens a lost connection when no transaction is open.
  void ensure_connected();
  void listen();

  std::string url_;
  std::unique_ptr<pg_conn, ConnectionCloser> connection_;
  std::unordered_map<std::string, std::string> statements_;  // SQL -> prepared name
  bool in_transaction_ = false;
  std::int64_t own_changes_ = 0;
  std::int64_t others_changes_ = 0;
  std::unordered_map<std::string, std::int64_t> others_changes_of_;  // by the table notified
  std::int64_t unheard_ = 0;  // times notifications may have been missed (connection lost)
};

}  // namespace grasp::postgres
