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

}  // namespace

SqliteConnection::SqliteConnection(const std::string& path, Options options) : db_(path) {
  db_.define_function("name_key", &name_key);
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
