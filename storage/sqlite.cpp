#include "sqlite.h"

#include <sqlite3.h>

#include <tuple>

#include "error.h"

namespace grasp::sqlite {
namespace {

[[noreturn]] void fail(sqlite3* db, int rc, const std::string& what) {
  const std::string message = what + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_FULL:
    case SQLITE_READONLY:
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
      throw Error(ErrorCode::kUnavailable, "database unavailable (" + message + ")");
    default:
      throw Error(ErrorCode::kInternal, "database error (" + message + ")");
  }
}

void check(sqlite3* db, int rc, const char* what) {
  if (rc != SQLITE_OK) fail(db, rc, what);
}

}  // namespace

void DatabaseCloser::operator()(sqlite3* db) const { sqlite3_close_v2(db); }
void StatementFinalizer::operator()(sqlite3_stmt* statement) const { sqlite3_finalize(statement); }

Database::Database(const std::string& path) {
  sqlite3* raw = nullptr;
  const int rc =
      sqlite3_open_v2(path.c_str(), &raw,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  db_.reset(raw);
  if (rc != SQLITE_OK) fail(raw, rc, "cannot open '" + path + "'");
  sqlite3_extended_result_codes(raw, 1);
  check(raw, sqlite3_busy_timeout(raw, 5000), "busy_timeout");
}

namespace {

// sql::Cursor over a Statement, for the repositories that run on either back end.
class SqliteCursor : public sql::Cursor {
 public:
  SqliteCursor(Database& db, std::string_view sql) : statement_(db, sql) {}
  void bind_text(int index, std::string_view text) override { statement_.bind(index, text); }
  void bind_int(int index, std::int64_t value) override { statement_.bind(index, value); }
  void bind_double(int index, double value) override { statement_.bind(index, value); }
  void bind_blob(int index, std::string_view bytes) override { statement_.bind_blob(index, bytes); }
  void bind_null(int index) override { statement_.bind_null(index); }
  bool step() override { return statement_.step(); }
  std::string column_text(int index) const override { return statement_.column_text(index); }
  std::int64_t column_int(int index) const override { return statement_.column_int(index); }
  double column_double(int index) const override { return statement_.column_double(index); }
  std::string column_blob(int index) const override { return statement_.column_blob(index); }
  bool column_is_null(int index) const override { return statement_.column_is_null(index); }
  void reset() override { statement_.reset(); }

 private:
  Statement statement_;
};

}  // namespace

std::unique_ptr<sql::Cursor> Database::prepare(std::string_view sql) {
  return std::make_unique<SqliteCursor>(*this, sql);
}

void Database::rollback() noexcept {
  sqlite3_exec(db_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Database::execute(const std::string& sql) {
  char* error = nullptr;
  const int rc = sqlite3_exec(db_.get(), sql.c_str(), nullptr, nullptr, &error);
  if (rc != SQLITE_OK) {
    const std::string message = error ? error : sqlite3_errstr(rc);
    sqlite3_free(error);
    fail(nullptr, rc, message);
  }
}

int Database::user_version() {
  Statement statement(*this, "PRAGMA user_version");
  statement.step();
  return static_cast<int>(statement.column_int(0));
}

void Database::set_user_version(int version) {
  execute("PRAGMA user_version = " + std::to_string(version));
}

std::optional<Database::Damage> Database::quick_check() {
  sqlite3_stmt* raw = nullptr;
  int rc = sqlite3_prepare_v2(db_.get(), "PRAGMA quick_check(5)", -1, &raw, nullptr);
  const Prepared statement(raw);
  Damage damage;
  std::string& problems = damage.problems;
  while (rc == SQLITE_OK || rc == SQLITE_ROW) {
    rc = sqlite3_step(statement.get());
    if (rc != SQLITE_ROW) break;
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(statement.get(), 0));
    std::string found = text ? text : "";
    if (found == "ok") continue;
    // The heading SQLite puts on the first finding of each database: the file is named anyway.
    if (found.rfind("*** in database", 0) == 0) found.erase(0, found.find('\n') + 1);
    if (!found.empty()) problems += (problems.empty() ? "" : "\n") + found;
  }
  switch (rc & 0xff) {
    case SQLITE_DONE:
      break;
    case SQLITE_NOTADB:
      damage.not_a_database = true;
      [[fallthrough]];
    case SQLITE_CORRUPT:
      problems += (problems.empty() ? "" : "\n") + std::string(sqlite3_errmsg(db_.get()));
      break;
    default:
      fail(db_.get(), rc, "quick_check");
  }
  if (problems.empty() && !damage.not_a_database) return std::nullopt;
  return damage;
}

std::int64_t Database::total_changes() const { return sqlite3_total_changes64(db_.get()); }

std::int64_t Database::data_version() {
  Statement statement(*this, "PRAGMA data_version");
  statement.step();
  return statement.column_int(0);
}

void Database::define_function(const char* name, std::string (*function)(std::string_view)) {
  using Function = std::string (*)(std::string_view);
  const auto call = [](sqlite3_context* context, int, sqlite3_value** arguments) {
    if (sqlite3_value_type(arguments[0]) == SQLITE_NULL) return sqlite3_result_null(context);
    const auto* text = reinterpret_cast<const char*>(sqlite3_value_text(arguments[0]));
    const std::string_view argument(text,
                                    static_cast<std::size_t>(sqlite3_value_bytes(arguments[0])));
    // No exception may cross SQLite's C frames: a failure becomes the statement's error.
    try {
      const std::string result = (*static_cast<Function*>(sqlite3_user_data(context)))(argument);
      sqlite3_result_text(context, result.data(), static_cast<int>(result.size()),
                          SQLITE_TRANSIENT);
    } catch (const std::exception& e) {
      sqlite3_result_error(context, e.what(), -1);
    }
  };
  const auto destroy = [](void* data) { delete static_cast<Function*>(data); };
  check(db_.get(),
        sqlite3_create_function_v2(db_.get(), name, 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC,
                                   new Function(function), call, nullptr, nullptr, destroy),
        "define SQL function");
}

std::pair<Database::Prepared, Database::Idle*> Database::take(std::string_view sql) {
  // Enough for the statements a call nests (a query inside another's loop), and for the SQL texts
  // the code writes (a filter's IN lists vary in length, so texts are not strictly a fixed set);
  // past either, a statement is finalized as usual.
  constexpr std::size_t kIdlePerSql = 4;
  constexpr std::size_t kSqlTexts = 128;
  auto it = idle_.find(std::string(sql));
  if (it == idle_.end() && idle_.size() < kSqlTexts) {
    it = idle_.emplace(std::string(sql), Idle{}).first;
    it->second.reserve(kIdlePerSql);
  }
  Idle* idle = it == idle_.end() ? nullptr : &it->second;
  if (idle && !idle->empty()) {
    Prepared statement = std::move(idle->back());
    idle->pop_back();
    return {std::move(statement), idle};
  }
  sqlite3_stmt* raw = nullptr;
  const int rc =
      sqlite3_prepare_v2(db_.get(), sql.data(), static_cast<int>(sql.size()), &raw, nullptr);
  Prepared statement(raw);
  check(db_.get(), rc, "prepare");
  // SQL of only white space or comments prepares to no statement at all.
  if (!statement) throw Error(ErrorCode::kInternal, "database error (no SQL statement to run)");
  return {std::move(statement), idle};
}

void Database::give_back(Prepared statement, Idle* idle) noexcept {
  sqlite3_reset(statement.get());
  sqlite3_clear_bindings(statement.get());
  if (idle && idle->size() < idle->capacity()) idle->push_back(std::move(statement));
}

Statement::Statement(Database& db, std::string_view sql) : db_(db) {
  std::tie(statement_, idle_) = db.take(sql);
}

Statement::~Statement() { Database::give_back(std::move(statement_), idle_); }

Statement& Statement::bind(int index, std::string_view text) {
  check(db_.handle(),
        sqlite3_bind_text(statement_.get(), index, text.data(), static_cast<int>(text.size()),
                          SQLITE_TRANSIENT),
        "bind");
  return *this;
}

Statement& Statement::bind(int index, std::int64_t value) {
  check(db_.handle(), sqlite3_bind_int64(statement_.get(), index, value), "bind");
  return *this;
}

Statement& Statement::bind(int index, double value) {
  check(db_.handle(), sqlite3_bind_double(statement_.get(), index, value), "bind");
  return *this;
}

Statement& Statement::bind_blob(int index, std::string_view bytes) {
  check(db_.handle(),
        sqlite3_bind_blob(statement_.get(), index, bytes.data(), static_cast<int>(bytes.size()),
                          SQLITE_TRANSIENT),
        "bind");
  return *this;
}

Statement& Statement::bind_null(int index) {
  check(db_.handle(), sqlite3_bind_null(statement_.get(), index), "bind");
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(statement_.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail(db_.handle(), rc, "step");
}

void Statement::run() {
  while (step()) {
  }
}

std::string Statement::column_text(int index) const {
  const auto* text = sqlite3_column_text(statement_.get(), index);
  const int size = sqlite3_column_bytes(statement_.get(), index);
  return text ? std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(size))
              : std::string();
}

std::int64_t Statement::column_int(int index) const {
  return sqlite3_column_int64(statement_.get(), index);
}

double Statement::column_double(int index) const {
  return sqlite3_column_double(statement_.get(), index);
}

std::string Statement::column_blob(int index) const {
  const void* blob = sqlite3_column_blob(statement_.get(), index);
  const int size = sqlite3_column_bytes(statement_.get(), index);
  return blob ? std::string(static_cast<const char*>(blob), static_cast<std::size_t>(size))
              : std::string();
}

bool Statement::column_is_null(int index) const {
  return sqlite3_column_type(statement_.get(), index) == SQLITE_NULL;
}

void Statement::reset() {
  sqlite3_reset(statement_.get());
  sqlite3_clear_bindings(statement_.get());
}

}  // namespace grasp::sqlite
