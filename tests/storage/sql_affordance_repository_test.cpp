#include "sql_affordance_repository.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <sqlite3.h>

#include <chrono>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "affordance_rows.h"
#include "expect_error.h"
#include "grasp_taxonomy.h"
#include "migrations.h"
#include "seed_affordances.h"
#include "sqlite.h"
#include "store_backends.h"
#include "temp_dir.h"

namespace grasp {
namespace {

using Repository = SqlAffordanceRepository;
using Kind = Precondition::Kind;

// Runs one query on its own connection and returns the first column of the first row.
std::string query_file(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* statement = nullptr;
  std::string out;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) == SQLITE_OK &&
      sqlite3_step(statement) == SQLITE_ROW && sqlite3_column_text(statement, 0) != nullptr) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(statement, 0));
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return out;
}

ObjectChange counts_change(const std::string& name, GraspDistribution counts) {
  ObjectChange change;
  change.name = name;
  change.counts = std::move(counts);
  return change;
}

Repository empty_memory() { return Repository(":memory:", Repository::Options{false}); }

// The repository's behaviour on either back end, each test on a database of its own.
class AffordanceStore : public test::StoreTest {
 protected:
  Repository open() const { return Repository(connect()); }
};

TEST(SqliteRepositorySeed, AFreshDatabaseHoldsTheSeedTable) {
  Repository repository(":memory:");
  EXPECT_EQ(repository.list().size(), seed_affordances().size());
  EXPECT_EQ(repository.revision(), 1);  // the seed is one write
  const auto mug = repository.find("mug");
  ASSERT_TRUE(mug);
  EXPECT_EQ(mug->revision, 1);
  EXPECT_DOUBLE_EQ(mug->counts.at("medium_wrap"), 4.0);
  ASSERT_TRUE(repository.find("Coffee Mug"));
  EXPECT_EQ(repository.find("Coffee Mug")->name, "mug");
  EXPECT_EQ(repository.integrity_check(), "ok");
}

TEST(SqliteRepositorySeed, SeedCanBeTurnedOff) {
  Repository repository = empty_memory();
  EXPECT_TRUE(repository.list().empty());
  EXPECT_EQ(repository.revision(), 0);
}

TEST(SqliteRepositorySeed, EverySeedGraspIsATaxonomyIdAndEveryNameIsDistinct) {
  std::set<std::string> keys;
  for (const auto& object : seed_affordances()) {
    EXPECT_TRUE(keys.insert(name_key(object.name)).second) << object.name;
    for (const auto& alias : object.aliases) {
      EXPECT_TRUE(keys.insert(name_key(alias)).second) << alias;
    }
    ASSERT_FALSE(object.counts.empty()) << object.name;
    for (const auto& [grasp, count] : object.counts) {
      const GraspType* type = find_grasp_type(grasp);
      ASSERT_NE(type, nullptr) << object.name << ": " << grasp;
      EXPECT_EQ(type->id, grasp) << "seed should use ids, not names";
      EXPECT_GT(count, 0.0);
    }
  }
  for (const char* required : {"mug", "apple", "knife", "pen", "bottle"}) {
    EXPECT_EQ(keys.count(required), 1u) << required;
  }
}

TEST(SqliteRepositorySeed, NoSeedAliasIsAnObjectOfTheReferenceCsvs) {
  const std::set<std::string> reference = {
      "bleachcleanser", "gelatinbox", "pottedmeatcan", "metalbowl", "spatula",
      "skillet",        "mug",        "plate",         "fork",      "abrasivesponge",
      "crackerbox",     "apple",      "pitcher",       "chipscan",  "pear",
      "banana",         "knife",      "peach",         "spoon"};
  for (const auto& object : seed_affordances()) {
    for (const auto& alias : object.aliases) {
      EXPECT_EQ(reference.count(name_key(alias)), 0u) << object.name << " alias " << alias;
    }
  }
}

TEST(SqliteRepositoryFile, MigratesByUserVersionInWalModeAndSeedsOnlyOnce) {
  test::TempDir dir;
  const std::string path = dir.file("affordances.db");
  {
    Repository repository(path);
    EXPECT_TRUE(repository.find("mug"));
    repository.remove("mug", {});
    EXPECT_EQ(repository.revision(), 2);
  }
  EXPECT_EQ(query_file(path, "PRAGMA user_version"), std::to_string(Repository::schema_version()));
  EXPECT_EQ(query_file(path, "PRAGMA journal_mode"), "wal");
  Repository reopened(path);
  EXPECT_FALSE(reopened.find("mug")) << "reopening must not seed again";
  EXPECT_EQ(reopened.revision(), 2);
  EXPECT_EQ(reopened.list().size(), seed_affordances().size() - 1);
}

TEST(SqliteRepositoryFile, EditsPersistAcrossReopen) {
  test::TempDir dir;
  const std::string path = dir.file("db.sqlite");
  {
    Repository repository(path, Repository::Options{false});
    ObjectChange change = counts_change("Teapot", {{"medium_wrap", 2}, {"fixed_hook", 1}});
    change.aliases = std::vector<std::string>{"kettle"};
    repository.apply(change);
    ObjectChange distribution;
    distribution.name = "Teapot";
    distribution.distribution = GraspDistribution{{"tripod", 1.0}};
    distribution.create_if_missing = false;
    repository.apply(distribution);
  }
  Repository reopened(path, Repository::Options{false});
  const auto teapot = reopened.find("KETTLE");
  ASSERT_TRUE(teapot);
  EXPECT_EQ(teapot->name, "Teapot");
  EXPECT_EQ(teapot->aliases, std::vector<std::string>{"kettle"});
  EXPECT_DOUBLE_EQ(teapot->counts.at("fixed_hook"), 1.0);
  ASSERT_TRUE(teapot->distribution);
  EXPECT_DOUBLE_EQ(teapot->distribution->at("tripod"), 1.0);
  EXPECT_EQ(teapot->revision, 2);
  EXPECT_EQ(reopened.revision(), 2);
}

TEST(SqliteRepositoryFile, AnOlderSchemaIsMigratedKeepingItsDataAndNotSeeded) {
  ASSERT_GE(Repository::schema_version(), 2) << "this test needs a migration after the first";
  test::TempDir dir;
  const std::string path = dir.file("v1.db");
  {
    // A database as the first release left it: migration 1 only, one object.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const std::string sql =
        schema_migrations()[0] +
        "INSERT INTO objects (id, key, name, revision) VALUES (1, 'teapot', "
        "'Teapot', 3);"
        "INSERT INTO counts (object_id, grasp, count) VALUES (1, 'medium_wrap', 2);"
        "UPDATE meta SET value = 3 WHERE key = 'revision';"
        "PRAGMA user_version = 1;";
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db);
    sqlite3_close(db);
  }
  const std::string kTables = "SELECT count(*) FROM sqlite_master WHERE type = 'table'";
  const int v1_tables = std::stoi(query_file(path, kTables));
  {
    Repository repository(path);
    ASSERT_EQ(repository.list().size(), 1u) << "an existing database is never seeded";
    EXPECT_EQ(repository.find("teapot")->counts, (GraspDistribution{{"medium_wrap", 2}}));
    EXPECT_EQ(repository.revision(), 3);
    EXPECT_EQ(repository.integrity_check(), "ok");
  }
  EXPECT_EQ(query_file(path, "PRAGMA user_version"), std::to_string(Repository::schema_version()));
  // The later migrations ran: they add tables.
  EXPECT_GT(std::stoi(query_file(path, kTables)), v1_tables);
}

// Keys are name_key()s stored beside the names; when name_key changes, a migration recomputes
// them. Version 2 stored keys that had lost every non-ASCII letter and every symbol.
TEST(SqliteRepositoryFile, StoredKeysAreRecomputedWithTheCurrentNameKey) {
  test::TempDir dir;
  const std::string path = dir.file("v2.db");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const std::string sql =
        schema_migrations()[0] + schema_migrations()[1] +
        "INSERT INTO objects (id, key, name, revision) VALUES (1, 'ber', 'über', 1), "
        "(2, 'c', 'C++', 1), (3, 'apple', 'apple', 1);"
        "INSERT INTO aliases (key, alias, object_id) VALUES ('pfel', 'Äpfel', 1);"
        "INSERT INTO counts (object_id, grasp, count) VALUES (1, 'tripod', 2), (2, 'lateral', 1),"
        " (3, 'power_sphere', 1);"
        "UPDATE meta SET value = 1 WHERE key = 'revision';"
        "PRAGMA user_version = 2;";
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db);
    sqlite3_close(db);
  }
  Repository repository(path);
  EXPECT_EQ(repository.find("Über")->name, "über");
  EXPECT_EQ(repository.find("ÄPFEL")->name, "über");
  EXPECT_EQ(repository.find("c++")->name, "C++");
  EXPECT_FALSE(repository.find("ber")) << "the old key no longer answers";
  EXPECT_FALSE(repository.find("pfel"));
  EXPECT_FALSE(repository.find("c"));
  EXPECT_EQ(repository.find("🍎apple"), std::nullopt);
  // A write of the old key is a new object, not the one whose letters it lost.
  EXPECT_TRUE(repository.apply(counts_change("ber", {{"medium_wrap", 1}})).created);
  EXPECT_EQ(repository.find("über")->counts, (GraspDistribution{{"tripod", 2}}));
  EXPECT_EQ(repository.list().size(), 4u);
  EXPECT_EQ(repository.integrity_check(), "ok");
}

TEST(SqliteRepositoryFile, ANewerSchemaIsRefusedNotDowngraded) {
  test::TempDir dir;
  const std::string path = dir.file("future.db");
  { Repository repository(path); }
  query_file(path, "PRAGMA user_version = 99");
  ASSERT_EQ(query_file(path, "PRAGMA user_version"), "99");
  EXPECT_GRASP_ERROR(Repository{path}, ErrorCode::kUnavailable, "schema version 99");
}

TEST(SqliteRepositoryFile, AnUnopenablePathIsUnavailable) {
  test::TempDir dir;
  EXPECT_GRASP_ERROR(Repository{dir.file("missing/dir/x.db")}, ErrorCode::kUnavailable,
                     "cannot open");
}

TEST_P(AffordanceStore, EveryWriteBumpsTheRevisionOnce) {
  Repository repository = open();
  const WriteResult created = repository.apply(counts_change("mug", {{"medium_wrap", 1}}));
  EXPECT_TRUE(created.created);
  EXPECT_EQ(created.object.revision, 1);
  EXPECT_EQ(repository.revision(), 1);
  const WriteResult updated = repository.apply(counts_change("mug", {{"tripod", 2}}));
  EXPECT_FALSE(updated.created);
  EXPECT_EQ(updated.object.name, "mug");
  EXPECT_EQ(updated.object.revision, 2);
  EXPECT_EQ(updated.object.counts, (GraspDistribution{{"tripod", 2}}));
  repository.apply(counts_change("pen", {{"writing_tripod", 1}}));
  EXPECT_EQ(repository.revision(), 3);
  EXPECT_EQ(repository.find("mug")->revision, 2) << "other objects keep their revision";
  repository.apply_all({counts_change("a", {{"tripod", 1}}), counts_change("b", {{"tripod", 1}})},
                       false);
  EXPECT_EQ(repository.revision(), 4);
  repository.remove("a", {});
  EXPECT_EQ(repository.revision(), 5);
}

TEST_P(AffordanceStore, ObservationsAccumulate) {
  Repository repository = open();
  ObjectChange add;
  add.name = "cup";
  add.add_counts = {{"medium_wrap", 2}};
  repository.apply(add);
  add.add_counts = {{"medium_wrap", 3}, {"tripod", 1}};
  const auto cup = repository.apply(add).object;
  EXPECT_DOUBLE_EQ(cup.counts.at("medium_wrap"), 5.0);
  EXPECT_DOUBLE_EQ(cup.counts.at("tripod"), 1.0);
}

TEST_P(AffordanceStore, ADistributionCanBeSetAndCleared) {
  Repository repository = open();
  ObjectChange change = counts_change("mug", {{"medium_wrap", 1}});
  change.distribution = GraspDistribution{{"tripod", 0.5}, {"lateral", 0.5}};
  EXPECT_TRUE(repository.apply(change).object.distribution);
  ObjectChange clear;
  clear.name = "mug";
  clear.distribution.emplace(std::nullopt);
  const auto mug = repository.apply(clear).object;
  EXPECT_FALSE(mug.distribution);
  EXPECT_EQ(mug.counts, (GraspDistribution{{"medium_wrap", 1}})) << "counts untouched";
}

// An object or task with neither counts nor a distribution would be ignored by recognition and
// left out of the CSV export (and so deleted by its re-import with replace=true).
TEST_P(AffordanceStore, AWriteThatWouldLeaveNoAffordanceIsRefusedWhole) {
  Repository repository = open();
  ObjectChange only_distribution;
  only_distribution.name = "orange";
  only_distribution.distribution = GraspDistribution{{"power_sphere", 1.0}};
  only_distribution.create_if_missing = true;
  repository.apply(only_distribution);
  const std::int64_t revision = repository.revision();
  ObjectChange clear;
  clear.name = "orange";
  clear.aliases = std::vector<std::string>{"satsuma"};
  clear.distribution.emplace(std::nullopt);
  EXPECT_GRASP_ERROR(repository.apply(clear), ErrorCode::kConflict,
                     "'orange' would have no affordance");
  const auto orange = repository.find("orange");
  ASSERT_TRUE(orange);
  EXPECT_EQ(orange->distribution, (GraspDistribution{{"power_sphere", 1.0}}));
  EXPECT_TRUE(orange->aliases.empty()) << "nothing of the refused write is kept";
  EXPECT_EQ(repository.revision(), revision);

  TaskChange peel;
  peel.object = "orange";
  peel.task = "peel";
  peel.distribution = GraspDistribution{{"tripod", 1.0}};
  repository.apply_task(peel);
  peel.distribution.emplace(std::nullopt);
  EXPECT_GRASP_ERROR(repository.apply_task(peel), ErrorCode::kConflict,
                     "the task 'peel' of 'orange' would have no affordance");
  ASSERT_EQ(repository.find("orange")->tasks.size(), 1u);
  EXPECT_TRUE(repository.find("orange")->tasks[0].distribution);
}

TEST_P(AffordanceStore, FindsByAliasAndRefusesTakenNames) {
  Repository repository = open();
  ObjectChange mug = counts_change("mug", {{"medium_wrap", 1}});
  mug.aliases = std::vector<std::string>{"cup", "coffee mug"};
  repository.apply(mug);
  repository.apply(counts_change("glass", {{"medium_wrap", 1}}));
  EXPECT_EQ(repository.find("Coffee-Mug")->name, "mug");
  EXPECT_FALSE(repository.find(""));
  EXPECT_FALSE(repository.find("--"));
  const std::int64_t before = repository.revision();

  ObjectChange steal;
  steal.name = "glass";
  steal.aliases = std::vector<std::string>{"tumbler", "CUP"};
  EXPECT_GRASP_ERROR(repository.apply(steal), ErrorCode::kConflict, "already names another object");
  EXPECT_EQ(repository.revision(), before);
  EXPECT_TRUE(repository.find("glass")->aliases.empty()) << "nothing of the failed write stays";
  EXPECT_FALSE(repository.find("tumbler"));

  // An alias is not a new name: a write to "cup" is a conflict naming the mug.
  EXPECT_GRASP_ERROR(repository.apply(counts_change("cup", {{"tripod", 1}})), ErrorCode::kConflict,
                     "'cup' is an alias of 'mug'");
  EXPECT_EQ(repository.revision(), before);
}

TEST_P(AffordanceStore, AWriteTakesOnlyAsMuchForgivenessAsItsMatchAllows) {
  Repository repository = open();
  ObjectChange mug = counts_change("mug", {{"medium_wrap", 1}});
  mug.aliases = std::vector<std::string>{"cup"};
  repository.apply(mug);
  const std::int64_t before = repository.revision();

  // kExactName, every write by name: the name byte for byte.
  EXPECT_GRASP_ERROR(repository.apply(counts_change("cup", {{"tripod", 1}})), ErrorCode::kConflict,
                     "'cup' is an alias of 'mug'; write to /v1/objects/mug");
  EXPECT_GRASP_ERROR(repository.apply(counts_change("Cup", {{"tripod", 1}})), ErrorCode::kConflict,
                     "'Cup' matches 'cup', an alias of 'mug'");
  EXPECT_GRASP_ERROR(repository.apply(counts_change("MUG", {{"tripod", 1}})), ErrorCode::kConflict,
                     "'MUG' is another spelling of 'mug'; write to /v1/objects/mug");
  EXPECT_GRASP_ERROR(repository.remove("cup", {}), ErrorCode::kConflict, "alias of 'mug'");
  EXPECT_GRASP_ERROR(repository.remove("Mug", {}), ErrorCode::kConflict, "spelling of 'mug'");
  EXPECT_EQ(repository.revision(), before);
  EXPECT_EQ(repository.find("mug")->counts, (GraspDistribution{{"medium_wrap", 1}}));

  // kSameSpelling, CSV columns: another spelling of the name, never an alias.
  ObjectChange column = counts_change("MUG", {{"tripod", 1}});
  column.match = WriteMatch::kSameSpelling;
  EXPECT_EQ(repository.apply(column).object.name, "mug");
  column.name = "cup";
  EXPECT_GRASP_ERROR(repository.apply(column), ErrorCode::kConflict,
                     "name the column 'mug': nothing was imported");

  // kNameOrAlias, annotations: as reads match.
  ObjectChange label;
  label.name = "Cup";
  label.match = WriteMatch::kNameOrAlias;
  label.add_counts = {{"lateral", 1}};
  EXPECT_EQ(repository.apply(label).object.counts,
            (GraspDistribution{{"tripod", 1}, {"lateral", 1}}));
  EXPECT_EQ(repository.list().size(), 1u);
}

TEST_P(AffordanceStore, FindNameAnswersTheObjectAndTheNameThatMatched) {
  Repository repository = open();
  ObjectChange mug = counts_change("mug", {{"medium_wrap", 1}});
  mug.aliases = std::vector<std::string>{"coffee mug"};
  repository.apply(mug);
  const auto by_alias = repository.find_name("Coffee-Mug");
  ASSERT_TRUE(by_alias);
  EXPECT_EQ(by_alias->object, "mug");
  EXPECT_EQ(by_alias->matched, "coffee mug");
  EXPECT_EQ(repository.find_name("MUG")->matched, "mug");
  EXPECT_FALSE(repository.find_name("teacup"));
  EXPECT_FALSE(repository.find_name("--"));
}

// Name resolution asks a lookup of every word it tries; each must search the key indexes. A
// plan, not a timing: a scan of 10k objects per word was what made an unknown name cost 507 ms.
TEST(SqliteRepository, ANameLookupSearchesTheKeyIndexesAndScansNoTable) {
  StoreConnection connection(":memory:", StoreConnection::Options{false});
  connection.with([](sql::Database& base) {
    auto& db = dynamic_cast<sqlite::Database&>(base);
    sqlite::Statement plan(db, std::string("EXPLAIN QUERY PLAN ") + affordance_rows::kKeyOwnerSql);
    plan.bind(1, std::string_view("mug"));
    int searches = 0;
    while (plan.step()) {
      const std::string detail = plan.column_text(3);
      EXPECT_EQ(detail.rfind("SCAN", 0), std::string::npos) << detail;
      if (detail.rfind("SEARCH", 0) == 0) ++searches;
    }
    EXPECT_GE(searches, 2) << "objects by key, aliases by key";
  });
}

TEST_P(AffordanceStore, RenamesKeepAliasesAndFreeTheOldName) {
  Repository repository = open();
  ObjectChange mug = counts_change("mug", {{"medium_wrap", 1}});
  mug.aliases = std::vector<std::string>{"cup"};
  repository.apply(mug);
  repository.apply(counts_change("glass", {{"medium_wrap", 1}}));

  ObjectChange rename;
  rename.name = "mug";
  rename.rename_to = "beaker";
  rename.create_if_missing = false;
  const auto beaker = repository.apply(rename).object;
  EXPECT_EQ(beaker.name, "beaker");
  EXPECT_EQ(beaker.aliases, std::vector<std::string>{"cup"});
  EXPECT_FALSE(repository.find("mug"));
  EXPECT_EQ(repository.find("cup")->name, "beaker");

  // Renaming onto the object's own alias turns the alias into the name.
  rename.name = "beaker";
  rename.rename_to = "Cup";
  const auto cup = repository.apply(rename).object;
  EXPECT_EQ(cup.name, "Cup");
  EXPECT_TRUE(cup.aliases.empty());

  const std::int64_t before = repository.revision();
  rename.name = "cup";
  rename.rename_to = "Glass";
  EXPECT_GRASP_ERROR(repository.apply(rename), ErrorCode::kConflict, "another spelling of 'Cup'");
  rename.name = "Cup";
  EXPECT_GRASP_ERROR(repository.apply(rename), ErrorCode::kConflict,
                     "already names another object");
  EXPECT_EQ(repository.revision(), before);
  EXPECT_EQ(repository.find("cup")->name, "Cup");

  rename.name = "nothing";
  EXPECT_GRASP_ERROR(repository.apply(rename), ErrorCode::kNotFound, "nothing");
}

TEST_P(AffordanceStore, PreconditionsAreCheckedInsideTheWrite) {
  Repository repository = open();
  const auto mug = repository.apply(counts_change("mug", {{"medium_wrap", 1}})).object;
  const std::int64_t before = repository.revision();

  ObjectChange stale = counts_change("mug", {{"tripod", 9}});
  stale.precondition = {Kind::kRevision, mug.revision + 7};
  EXPECT_GRASP_ERROR(repository.apply(stale), ErrorCode::kPreconditionFailed, "is at revision");
  ObjectChange absent = counts_change("mug", {{"tripod", 9}});
  absent.precondition = {Kind::kAbsent, 0};
  EXPECT_GRASP_ERROR(repository.apply(absent), ErrorCode::kPreconditionFailed, "already exists");
  ObjectChange exists = counts_change("pen", {{"tripod", 9}});
  exists.precondition = {Kind::kExists, 0};
  EXPECT_GRASP_ERROR(repository.apply(exists), ErrorCode::kPreconditionFailed, "does not exist");
  EXPECT_GRASP_ERROR(repository.remove("mug", {Kind::kRevision, mug.revision + 1}),
                     ErrorCode::kPreconditionFailed, "is at revision");
  EXPECT_EQ(repository.revision(), before);
  EXPECT_EQ(repository.find("mug")->counts, mug.counts);
  EXPECT_FALSE(repository.find("pen"));

  ObjectChange fresh = counts_change("mug", {{"tripod", 9}});
  fresh.precondition = {Kind::kRevision, mug.revision};
  EXPECT_EQ(repository.apply(fresh).object.counts, (GraspDistribution{{"tripod", 9}}));
  repository.remove("mug", {Kind::kRevision, repository.find("mug")->revision});
  EXPECT_FALSE(repository.find("mug"));
}

TEST_P(AffordanceStore, AFailingBatchChangesNothing) {
  Repository repository = open();
  ObjectChange mug = counts_change("mug", {{"medium_wrap", 1}});
  mug.aliases = std::vector<std::string>{"cup"};
  repository.apply(mug);
  const std::int64_t before = repository.revision();

  // The third change names the mug again in another spelling: the whole batch is refused.
  ObjectChange mug_again = counts_change("MUG", {{"lateral", 1}});
  mug_again.match = WriteMatch::kSameSpelling;
  EXPECT_GRASP_ERROR(repository.apply_all({counts_change("pen", {{"tripod", 1}}),
                                           counts_change("mug", {{"tripod", 1}}), mug_again},
                                          true),
                     ErrorCode::kConflict, "nothing was imported");
  EXPECT_EQ(repository.revision(), before);
  EXPECT_FALSE(repository.find("pen"));
  EXPECT_EQ(repository.find("mug")->counts, (GraspDistribution{{"medium_wrap", 1}}));
}

TEST_P(AffordanceStore, ReplaceAllDeletesTheObjectsNotNamed) {
  Repository repository = open();
  ObjectChange mug = counts_change("mug", {{"medium_wrap", 1}});
  mug.aliases = std::vector<std::string>{"cup"};
  repository.apply(mug);
  repository.apply(counts_change("glass", {{"medium_wrap", 1}}));
  repository.apply_all({counts_change("pen", {{"tripod", 1}})}, true);
  ASSERT_EQ(repository.list().size(), 1u);
  EXPECT_EQ(repository.list()[0].name, "pen");
  // The deleted object's alias went with it.
  EXPECT_FALSE(repository.find("cup"));
  EXPECT_TRUE(repository.apply(counts_change("cup", {{"tripod", 1}})).created);
}

TEST_P(AffordanceStore, RemovingAMissingObjectIsNotFound) {
  Repository repository = open();
  EXPECT_GRASP_ERROR(repository.remove("ghost", {}), ErrorCode::kNotFound, "ghost");
  EXPECT_EQ(repository.revision(), 0);
}

TEST_P(AffordanceStore, ListsObjectsOrderedByName) {
  Repository repository = open();
  for (const char* name : {"pen", "Apple", "mug"}) {
    repository.apply(counts_change(name, {{"tripod", 1}}));
  }
  std::vector<std::string> names;
  for (const auto& object : repository.list()) names.push_back(object.name);
  EXPECT_EQ(names, (std::vector<std::string>{"Apple", "mug", "pen"}));
}

// Each writer on a connection of its own, as processes or replicas are: the database's write
// lock, not the connection's mutex, is what serializes them.
TEST_P(AffordanceStore, ConcurrentWritersAreSerialized) {
  Repository repository = open();
  constexpr int kThreads = 4;
  constexpr int kWrites = 25;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([this] {
      Repository writer = open();
      ObjectChange add;
      add.name = "mug";
      add.add_counts = {{"medium_wrap", 1}};
      for (int i = 0; i < kWrites; ++i) {
        writer.apply(add);
        writer.find("mug");
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_DOUBLE_EQ(repository.find("mug")->counts.at("medium_wrap"), kThreads * kWrites);
  EXPECT_EQ(repository.revision(), kThreads * kWrites);
}

// Another replica's write reaches this one's cached reads through the notification, before its
// next read: no stale answer, whenever the read comes.
TEST_P(AffordanceStore, AWriteThroughAnotherConnectionIsSeenByTheNextRead) {
  Repository here = open();
  Repository there = open();
  here.apply(counts_change("mug", {{"medium_wrap", 1}}));
  ASSERT_EQ(there.find("mug")->counts, (GraspDistribution{{"medium_wrap", 1}}));
  for (int i = 2; i < 12; ++i) {
    here.apply(counts_change("mug", {{"medium_wrap", static_cast<double>(i)}}));
    // The SQLite cache rechecks other connections' commits every 2 ms; PostgreSQL's
    // notification may take a moment to arrive. Either way, well within the 1 s promised.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (there.find("mug")->counts.at("medium_wrap") != i &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_EQ(there.find("mug")->counts.at("medium_wrap"), i);
  }
}

// A replica whose database connection was cut answers unavailable (503) once, then reconnects.
// Affordances per task, on either back end: written, read with the object, guarded by their
// revision, moved by an annotation that names the task, deleted with nothing else.
TEST_P(AffordanceStore, TasksAreStoredWithTheirObjectAndGuardedByTheirRevision) {
  Repository repository = open();
  repository.apply(counts_change("mug", {{"medium_wrap", 3}}));
  TaskChange hang;
  hang.object = "mug";
  hang.task = "hang";
  hang.counts = GraspDistribution{{"hook", 2}};
  const TaskWriteResult created = repository.apply_task(hang);
  EXPECT_TRUE(created.created);
  EXPECT_EQ(created.task.counts, (GraspDistribution{{"hook", 2}}));
  EXPECT_EQ(created.object.revision, created.task.revision) << "the object moves with its task";
  hang.counts.reset();
  hang.add_counts = {{"hook", 1}};
  hang.precondition = {Precondition::Kind::kRevision, created.task.revision};
  const TaskWriteResult added = repository.apply_task(hang);
  EXPECT_EQ(added.task.counts, (GraspDistribution{{"hook", 3}}));
  EXPECT_GRASP_ERROR(repository.apply_task(hang), ErrorCode::kPreconditionFailed,
                     "is at revision 3, not 2");
  TaskChange spelled = hang;
  spelled.task = "Hang";
  spelled.precondition = {};
  EXPECT_GRASP_ERROR(repository.apply_task(spelled), ErrorCode::kConflict, "another spelling");
  const auto mug = Repository(connect()).find("mug");
  ASSERT_TRUE(mug);
  ASSERT_EQ(mug->tasks.size(), 1u);
  EXPECT_EQ(mug->tasks[0].name, "hang");
  EXPECT_EQ(mug->counts, (GraspDistribution{{"medium_wrap", 3}})) << "the object's own stay";
  repository.remove_task("mug", "hang", {});
  EXPECT_TRUE(repository.find("mug")->tasks.empty());
  EXPECT_GRASP_ERROR(repository.remove_task("mug", "hang", {}), ErrorCode::kNotFound, "hang");
}

using PostgresStore = AffordanceStore;

TEST_P(PostgresStore, ACutConnectionIsUnavailableThenReopened) {
  auto connection = connect();
  Repository repository(connection);
  repository.apply(counts_change("mug", {{"medium_wrap", 1}}));
  ASSERT_TRUE(repository.find("mug"));
  EXPECT_FALSE(repository.find("pen"));  // cached as absent
  Repository(connect()).apply(counts_change("pen", {{"tripod", 1}}));
  connection->with([this](sql::Database& db) {
    const int pid = PQbackendPID(static_cast<postgres::Database&>(db).handle());
    postgres::Database admin(location());
    admin.execute("SELECT pg_terminate_backend(" + std::to_string(pid) + ")");
  });
  EXPECT_GRASP_ERROR(repository.find("mug"), ErrorCode::kUnavailable, "database unavailable");
  ASSERT_TRUE(repository.find("mug"));
  EXPECT_TRUE(repository.find("pen")) << "what changed while it was cut is read afresh";
  repository.apply(counts_change("mug", {{"tripod", 2}}));
  EXPECT_EQ(Repository(connect()).find("mug")->counts, (GraspDistribution{{"tripod", 2}}));
}

INSTANTIATE_TEST_SUITE_P(Backends, AffordanceStore,
                         ::testing::Values(test::Backend::kSqlite, test::Backend::kPostgres),
                         test::backend_name);
INSTANTIATE_TEST_SUITE_P(Backends, PostgresStore, ::testing::Values(test::Backend::kPostgres),
                         test::backend_name);

}  // namespace
}  // namespace grasp
