#include "store_connection.h"

#include "affordance_rows.h"
#include "error.h"
#include "migrations.h"
#include "name_key.h"
#include "postgres.h"
#include "seed_affordances.h"
#include "sqlite.h"

namespace grasp {
namespace {

void seed(sql::Database& db) {
  const std::int64_t revision = affordance_rows::bump_revision(db);
  for (const auto& object : seed_affordances()) {
    ObjectChange change;
    change.name = object.name;
    change.aliases = object.aliases;
    change.counts = GraspDistribution(object.counts.begin(), object.counts.end());
    affordance_rows::apply_change(db, change, revision);
  }
}

void check_not_newer(int version, std::size_t migrations) {
  if (version > static_cast<int>(migrations)) {
    throw Error(ErrorCode::kUnavailable,
                "the database has schema version " + std::to_string(version) +
                    ", newer than this build's " + std::to_string(migrations));
  }
}

// The version is read before the write lock (the usual case, nothing to do, takes no lock) and
// again under it: another process, or a replica starting at the same time, may have migrated.
void migrate(sql::Database& db, const std::vector<std::string>& migrations, bool seed_new) {
  const int seen = db.schema_version();
  check_not_newer(seen, migrations.size());
  if (seen == static_cast<int>(migrations.size())) return;
  sql::Transaction transaction(db);
  const int version = db.schema_version();
  check_not_newer(version, migrations.size());
  if (version == static_cast<int>(migrations.size())) return;
  for (std::size_t i = static_cast<std::size_t>(version); i < migrations.size(); ++i) {
    db.execute(migrations[i]);
  }
  db.set_schema_version(static_cast<int>(migrations.size()));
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

std::unique_ptr<sql::Database> open_sqlite(const std::string& path) {
  auto db = std::make_unique<sqlite::Database>(path);
  db->define_function("name_key", &name_key);
  if (path != ":memory:") refuse_damaged(*db, path);
  db->execute("PRAGMA foreign_keys = ON");
  if (path != ":memory:") {
    db->execute("PRAGMA journal_mode = WAL");
    // FULL: a write acknowledged to a client is on disk, not only in the OS cache.
    db->execute("PRAGMA synchronous = FULL");
  }
  return db;
}

}  // namespace

StoreConnection::StoreConnection(const std::string& location, Options options) {
  if (postgres::is_url(location)) {
    db_ = std::make_unique<postgres::Database>(location);
    migrate(*db_, postgres_migrations(), options.seed);
  } else {
    db_ = open_sqlite(location);
    migrate(*db_, schema_migrations(), options.seed);
  }
}

int StoreConnection::schema_version() { return static_cast<int>(schema_migrations().size()); }

std::string StoreConnection::integrity_check() {
  return with([](sql::Database& db) {
    auto* file = dynamic_cast<sqlite::Database*>(&db);
    if (!file)
      throw Error(ErrorCode::kInternal,
                  "integrity_check is SQLite's: PostgreSQL checks its own pages");
    sqlite::Statement statement(*file, "PRAGMA integrity_check");
    std::string result;
    while (statement.step()) result += (result.empty() ? "" : "\n") + statement.column_text(0);
    return result;
  });
}

}  // namespace grasp
