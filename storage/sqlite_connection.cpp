#include "sqlite_connection.h"

#include "affordance_rows.h"
#include "error.h"
#include "migrations.h"
#include "name_key.h"
#include "seed_affordances.h"

namespace grasp {
namespace {

void seed(sqlite::Database& db) {
  const std::int64_t revision = affordance_rows::bump_revision(db);
  for (const auto& object : seed_affordances()) {
    ObjectChange change;
    change.name = object.name;
    change.aliases = object.aliases;
    change.counts = GraspDistribution(object.counts.begin(), object.counts.end());
    affordance_rows::apply_change(db, change, revision);
  }
}

void migrate(sqlite::Database& db, bool seed_new) {
  const auto& migrations = schema_migrations();
  const int version = db.user_version();
  if (version > static_cast<int>(migrations.size())) {
    throw Error(ErrorCode::kUnavailable,
                "the database has schema version " + std::to_string(version) +
                    ", newer than this build's " + std::to_string(migrations.size()));
  }
  if (version == static_cast<int>(migrations.size())) return;
  sqlite::Transaction transaction(db);
  for (std::size_t i = static_cast<std::size_t>(version); i < migrations.size(); ++i) {
    db.execute(migrations[i]);
  }
  db.set_user_version(static_cast<int>(migrations.size()));
  if (version == 0 && seed_new) seed(db);
  transaction.commit();
}

// Refuses a damaged file before anything else reads it: opened, it passed /health while every
// route that touched a corrupt page answered 500.
void refuse_damaged(sqlite::Database& db, const std::string& path) {
  const auto damage = db.quick_check();
  if (!damage) return;
  std::string problems = damage->problems;
  for (auto at = problems.find('\n'); at != std::string::npos; at = problems.find('\n', at)) {
    problems.replace(at, 1, "; ");
  }
  const std::string recover = "sqlite3 " + path + " \".recover\" | sqlite3 " + path + ".recovered";
  if (damage->not_a_database) {
    throw Error(ErrorCode::kUnavailable,
                path + " is not a SQLite database (" + problems +
                    "): point --db at the server's database file, or at a new path to start "
                    "a fresh one");
  }
  throw Error(ErrorCode::kUnavailable,
              path + " is corrupt (PRAGMA quick_check: " + problems +
                  "); the server will not start on it. Stop every process using it, then "
                  "restore a backup, or recover what SQLite can still read with: " +
                  recover + " and start with --db " + path + ".recovered");
}

}  // namespace

SqliteConnection::SqliteConnection(const std::string& path, Options options) : db_(path) {
  db_.define_function("name_key", &name_key);
  if (path != ":memory:") refuse_damaged(db_, path);
  db_.execute("PRAGMA foreign_keys = ON");
  if (path != ":memory:") {
    db_.execute("PRAGMA journal_mode = WAL");
    // FULL: a write acknowledged to a client is on disk, not only in the OS cache.
    db_.execute("PRAGMA synchronous = FULL");
  }
  migrate(db_, options.seed);
}

int SqliteConnection::schema_version() { return static_cast<int>(schema_migrations().size()); }

std::string SqliteConnection::integrity_check() {
  return with([](sqlite::Database& db) {
    sqlite::Statement statement(db, "PRAGMA integrity_check");
    std::string result;
    while (statement.step()) result += (result.empty() ? "" : "\n") + statement.column_text(0);
    return result;
  });
}

}  // namespace grasp
