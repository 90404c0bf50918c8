#include "postgres.h"

#include <libpq-fe.h>

#include <charconv>
#include <cstdlib>
#include <optional>
#include <vector>

#include "error.h"

namespace grasp::postgres {
namespace {

// Every writer of every replica takes this transaction-scoped advisory lock first: PostgreSQL's
// counterpart of SQLite's one writer ("grasp" in ASCII).
constexpr std::int64_t kWriteLock = 0x6772617370;

struct ResultClearer {
  void operator()(PGresult* result) const { PQclear(result); }
};
using Result = std::unique_ptr<PGresult, ResultClearer>;

std::string trimmed(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

// Unreachable, shutting down, out of resources, a lock not granted in time, or a transaction the
// server chose to abort: a client may retry. Everything else is a bug or damage.
bool is_transient(const std::string& state) {
  const std::string klass = state.substr(0, 2);
  return klass == "08" || klass == "53" || klass == "57" || state == "40001" || state == "40P01" ||
         state == "55P03";
}

[[noreturn]] void fail(pg_conn* connection, const PGresult* result, const std::string& what) {
  const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const std::string message =
      trimmed(result && *PQresultErrorMessage(result) ? PQresultErrorMessage(result)
                                                      : PQerrorMessage(connection));
  const bool lost = PQstatus(connection) != CONNECTION_OK;
  if (lost || (state && is_transient(state))) {
    throw Error(ErrorCode::kUnavailable, "database unavailable (" + what + ": " + message + ")");
  }
  throw Error(ErrorCode::kInternal, "database error (" + what + ": " + message + ")");
}

Result checked(pg_conn* connection, PGresult* raw, const std::string& what) {
  Result result(raw);
  const ExecStatusType status = result ? PQresultStatus(result.get()) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(connection, result.get(), what);
  return result;
}

// A statement that may have changed rows: anything but a query.
bool is_change(const PGresult* result) {
  const std::string_view tag = PQcmdStatus(const_cast<PGresult*>(result));
  return !tag.empty() && tag.substr(0, 6) != "SELECT";
}

}  // namespace

bool is_url(std::string_view location) {
  return location.rfind("postgresql://", 0) == 0 || location.rfind("postgres://", 0) == 0;
}

std::string to_postgres_placeholders(std::string_view sql) {
  std::string out;
  out.reserve(sql.size());
  char quote = 0;  // ' or " while inside a quoted string or identifier
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char c = sql[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '\'' || c == '"') {
      quote = c;
    } else if (c == '?' && i + 1 < sql.size() && sql[i + 1] >= '0' && sql[i + 1] <= '9') {
      out += '$';
      continue;
    }
    out += c;
  }
  return out;
}

std::string redact_url(std::string_view url) {
  const std::size_t scheme = url.find("://");
  const std::size_t at = url.find('@');
  if (scheme == std::string_view::npos || at == std::string_view::npos || at < scheme) {
    return std::string(url);
  }
  const std::size_t colon = url.find(':', scheme + 3);
  if (colon == std::string_view::npos || colon > at) return std::string(url);
  return std::string(url.substr(0, colon + 1)) + "***" + std::string(url.substr(at));
}

void ConnectionCloser::operator()(pg_conn* connection) const { PQfinish(connection); }

// A prepared statement's run: parameters as text (the server infers their types from the SQL),
// blobs as binary bytea; results as text, read whole on the first step().
class PgCursor : public sql::Cursor {
 public:
  // `name` of the prepared statement, or empty to send `sql` itself (past the texts prepared).
  PgCursor(Database& db, std::string name, std::string sql)
      : db_(db), name_(std::move(name)), sql_(std::move(sql)) {}

  void bind_text(int index, std::string_view text) override { set(index, std::string(text), 0); }
  void bind_int(int index, std::int64_t value) override { set(index, std::to_string(value), 0); }
  void bind_double(int index, double value) override {
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;
    set(index, std::string(buffer, end), 0);
  }
  void bind_blob(int index, std::string_view bytes) override { set(index, std::string(bytes), 1); }
  void bind_null(int index) override { set(index, std::nullopt, 0); }

  bool step() override {
    if (!result_) run();
    return ++row_ < PQntuples(result_.get());
  }
  std::string column_text(int index) const override {
    return std::string(PQgetvalue(result_.get(), row_, index),
                       static_cast<std::size_t>(PQgetlength(result_.get(), row_, index)));
  }
  std::int64_t column_int(int index) const override {
    return std::strtoll(PQgetvalue(result_.get(), row_, index), nullptr, 10);
  }
  double column_double(int index) const override {
    return std::strtod(PQgetvalue(result_.get(), row_, index), nullptr);
  }
  std::string column_blob(int index) const override {
    if (column_is_null(index)) return {};
    std::size_t size = 0;
    unsigned char* bytes = PQunescapeBytea(
        reinterpret_cast<const unsigned char*>(PQgetvalue(result_.get(), row_, index)), &size);
    if (!bytes) throw Error(ErrorCode::kInternal, "database error (out of memory reading a blob)");
    std::string out(reinterpret_cast<const char*>(bytes), size);
    PQfreemem(bytes);
    return out;
  }
  bool column_is_null(int index) const override {
    return PQgetisnull(result_.get(), row_, index) != 0;
  }
  void reset() override {
    result_.reset();
    row_ = -1;
    values_.clear();
    formats_.clear();
  }

 private:
  void set(int index, std::optional<std::string> value, int format) {
    const auto at = static_cast<std::size_t>(index - 1);
    if (values_.size() <= at) {
      values_.resize(at + 1);
      formats_.resize(at + 1, 0);
    }
    values_[at] = std::move(value);
    formats_[at] = format;
  }

  void run() {
    std::vector<const char*> values;
    std::vector<int> lengths;
    for (const auto& value : values_) {
      values.push_back(value ? value->data() : nullptr);
      lengths.push_back(value ? static_cast<int>(value->size()) : 0);
    }
    pg_conn* connection = db_.handle();
    const int count = static_cast<int>(values.size());
    result_ =
        checked(connection,
                name_.empty() ? PQexecParams(connection, sql_.c_str(), count, nullptr,
                                             values.data(), lengths.data(), formats_.data(), 0)
                              : PQexecPrepared(connection, name_.c_str(), count, values.data(),
                                               lengths.data(), formats_.data(), 0),
                "run");
    if (is_change(result_.get()) && !db_.in_transaction_) ++db_.own_changes_;
    row_ = -1;
  }

  Database& db_;
  std::string name_;
  std::string sql_;
  std::vector<std::optional<std::string>> values_;
  std::vector<int> formats_;
  Result result_;
  int row_ = -1;
};

Database::Database(const std::string& url) : url_(url) {
  // The URL comes last, so what it says overrides these defaults.
  const char* keywords[] = {"connect_timeout", "application_name", "dbname", nullptr};
  const char* values[] = {"5", "grasp-server", url.c_str(), nullptr};
  connection_.reset(PQconnectdbParams(keywords, values, 1));
  if (!connection_ || PQstatus(connection_.get()) != CONNECTION_OK) {
    throw Error(ErrorCode::kUnavailable,
                "cannot connect to " + redact_url(url) + " (" +
                    trimmed(connection_ ? PQerrorMessage(connection_.get()) : "out of memory") +
                    ")");
  }
  // As SQLite's busy timeout: a writer waits this long for the write lock, then is unavailable.
  execute("SET lock_timeout = '5s'");
  listen();
}

Database::~Database() = default;

void Database::listen() { execute(std::string("LISTEN ") + kChannel); }

void Database::ensure_connected() {
  if (PQstatus(connection_.get()) == CONNECTION_OK || in_transaction_) return;
  PQreset(connection_.get());
  if (PQstatus(connection_.get()) != CONNECTION_OK) fail(connection_.get(), nullptr, "reconnect");
  statements_.clear();
  execute("SET lock_timeout = '5s'");
  listen();
  ++others_changes_;  // what changed while it was down went unheard
  ++unheard_;
}

std::string Database::prepared(std::string_view sql) {
  // Enough for the SQL texts the code writes; a filter's IN lists vary in length, so past this
  // many a text is sent unprepared.
  constexpr std::size_t kPrepared = 128;
  const std::string text(sql);
  auto it = statements_.find(text);
  if (it != statements_.end()) return it->second;
  if (statements_.size() >= kPrepared) return {};
  const std::string name = "s" + std::to_string(statements_.size() + 1);
  checked(
      connection_.get(),
      PQprepare(connection_.get(), name.c_str(), to_postgres_placeholders(sql).c_str(), 0, nullptr),
      "prepare");
  return statements_.emplace(text, name).first->second;
}

std::unique_ptr<sql::Cursor> Database::prepare(std::string_view sql) {
  ensure_connected();
  std::string name = prepared(sql);
  std::string unprepared = name.empty() ? to_postgres_placeholders(sql) : std::string();
  return std::make_unique<PgCursor>(*this, std::move(name), std::move(unprepared));
}

void Database::execute(const std::string& sql) {
  if (sql.rfind("SET ", 0) != 0 && sql.rfind("LISTEN ", 0) != 0) ensure_connected();
  const Result result =
      checked(connection_.get(), PQexec(connection_.get(), sql.c_str()), "execute");
  if (is_change(result.get()) && !in_transaction_) ++own_changes_;
}

void Database::begin_write() {
  ensure_connected();
  execute("BEGIN");
  in_transaction_ = true;
  try {
    execute("SELECT pg_advisory_xact_lock(" + std::to_string(kWriteLock) + ")");
  } catch (...) {
    rollback();  // no Transaction exists yet to roll it back (its constructor is what threw)
    throw;
  }
}

void Database::commit() {
  execute("COMMIT");
  in_transaction_ = false;
  ++own_changes_;
}

void Database::rollback() noexcept {
  in_transaction_ = false;
  PQclear(PQexec(connection_.get(), "ROLLBACK"));
}

int Database::schema_version() {
  const Result exists =
      checked(connection_.get(),
              // A scan of the catalog under this statement's snapshot, not to_regclass(): a
              // replica that looked before another created the table would get its cached
              // "no such table" back inside the migration's lock, and migrate twice.
              PQexec(connection_.get(),
                     "SELECT CASE WHEN EXISTS (SELECT 1 FROM pg_catalog.pg_class c "
                     "JOIN pg_catalog.pg_namespace n ON n.oid = c.relnamespace "
                     "WHERE c.relname = 'schema_version' AND n.nspname = current_schema()) "
                     "THEN 't' ELSE 'f' END"),
              "schema version");
  if (std::string_view(PQgetvalue(exists.get(), 0, 0)) != "t") return 0;
  const Result version =
      checked(connection_.get(), PQexec(connection_.get(), "SELECT version FROM schema_version"),
              "schema version");
  if (PQntuples(version.get()) != 1) {
    throw Error(ErrorCode::kUnavailable,
                "the database's schema_version table does not hold one row: it is not this "
                "server's database, or it was edited by hand");
  }
  return std::atoi(PQgetvalue(version.get(), 0, 0));
}

void Database::set_schema_version(int version) {
  execute("UPDATE schema_version SET version = " + std::to_string(version));
}

std::int64_t Database::others_changes() {
  pg_conn* connection = connection_.get();
  if (!PQconsumeInput(connection)) {  // lost: assume anything changed
    ++unheard_;
    return ++others_changes_;
  }
  const int own = PQbackendPID(connection);
  while (PGnotify* notification = PQnotifies(connection)) {
    if (notification->be_pid != own) {
      ++others_changes_;
      ++others_changes_of_[notification->extra];
    }
    PQfreemem(notification);
  }
  return others_changes_;
}

std::int64_t Database::others_changes_of(std::string_view table) {
  others_changes();
  const auto it = others_changes_of_.find(std::string(table));
  // What went unheard while the connection was down may have changed every table.
  return unheard_ + (it == others_changes_of_.end() ? 0 : it->second);
}

bool Database::try_lock_session(std::int64_t key) {
  sql::Statement lock(*this, "SELECT CASE WHEN pg_try_advisory_lock(?1) THEN 1 ELSE 0 END");
  lock.bind(1, key);
  lock.step();
  return lock.column_int(0) == 1;
}

void Database::unlock_session(std::int64_t key) noexcept {
  const std::string sql = "SELECT pg_advisory_unlock(" + std::to_string(key) + ")";
  PQclear(PQexec(connection_.get(), sql.c_str()));
}

}  // namespace grasp::postgres
