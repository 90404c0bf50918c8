#include "affordance_read_cache.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "error.h"
#include "sql_affordance_repository.h"
#include "sqlite.h"
#include "temp_dir.h"

namespace grasp {
namespace {

using Repository = SqlAffordanceRepository;

ObjectChange add_counts(const std::string& name, GraspDistribution counts) {
  ObjectChange change;
  change.name = name;
  change.add_counts = std::move(counts);
  return change;
}

double count_of(const Repository& repository, const std::string& name, const std::string& grasp) {
  const auto object = repository.find(name);
  return object && object->counts.count(grasp) ? object->counts.at(grasp) : 0.0;
}

// SQL on a connection of its own, as another process (the CLI's import-csv) would write.
void execute_elsewhere(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK) << error;
  sqlite3_free(error);
  sqlite3_close(db);
}

// A read starting this long after another connection's commit sees it.
void past_the_recheck() {
  std::this_thread::sleep_for(AffordanceReadCache::kRecheck + std::chrono::milliseconds(1));
}

TEST(AffordanceReadCache, AReadSeesACommitOfAnotherConnection) {
  test::TempDir dir;
  const std::string path = dir.file("db.sqlite");
  Repository reader(path, Repository::Options{false});
  Repository writer(path, Repository::Options{false});
  EXPECT_FALSE(reader.find("mug"));  // remembered as missing
  writer.apply(add_counts("mug", {{"medium_wrap", 2}}));
  past_the_recheck();
  EXPECT_DOUBLE_EQ(count_of(reader, "mug", "medium_wrap"), 2.0);  // remembered now
  writer.apply(add_counts("mug", {{"medium_wrap", 3}}));
  past_the_recheck();
  EXPECT_DOUBLE_EQ(count_of(reader, "mug", "medium_wrap"), 5.0);
  execute_elsewhere(path, "UPDATE counts SET count = 7 WHERE grasp = 'medium_wrap'");
  past_the_recheck();
  EXPECT_DOUBLE_EQ(count_of(reader, "mug", "medium_wrap"), 7.0);
}

TEST(AffordanceReadCache, AnotherConnectionsCommitIsSeenOnceTheRecheckIsDue) {
  test::TempDir dir;
  const std::string path = dir.file("db.sqlite");
  sqlite::Database db(path);
  db.execute("CREATE TABLE t (x INTEGER)");
  ObjectAffordance object;
  object.name = "A";
  AffordanceReadCache every_read(AffordanceReadCache::Clock::duration::zero());
  AffordanceReadCache hourly(std::chrono::hours(1));
  for (AffordanceReadCache* cache : {&every_read, &hourly}) {
    EXPECT_EQ(cache->find(db, "a"), nullptr);
    cache->store("a", object);
  }
  execute_elsewhere(path, "INSERT INTO t VALUES (1)");
  EXPECT_EQ(every_read.find(db, "a"), nullptr);
  EXPECT_NE(hourly.find(db, "a"), nullptr) << "another process's commit waits for the recheck";
  db.execute("INSERT INTO t VALUES (2)");
  EXPECT_EQ(hourly.find(db, "a"), nullptr) << "a change through this connection is seen at once";
}

TEST(AffordanceReadCache, AReadSeesAWriteOfAnotherRepositoryOnTheSameConnection) {
  // As the annotation store writes an object's counts through the shared connection.
  auto connection = std::make_shared<StoreConnection>(":memory:", StoreConnection::Options{false});
  Repository reader(connection);
  Repository writer(connection);
  reader.apply(add_counts("cup", {{"tripod", 1}}));
  EXPECT_DOUBLE_EQ(count_of(reader, "cup", "tripod"), 1.0);
  writer.apply(add_counts("cup", {{"tripod", 1}}));
  EXPECT_DOUBLE_EQ(count_of(reader, "cup", "tripod"), 2.0);
  writer.remove("cup", {});
  EXPECT_FALSE(reader.find("cup"));
}

TEST(AffordanceReadCache, AWriteThatRollsBackLeavesTheReadsAsTheyWere) {
  Repository repository(":memory:", Repository::Options{false});
  repository.apply(add_counts("mug", {{"medium_wrap", 1}}));
  EXPECT_DOUBLE_EQ(count_of(repository, "mug", "medium_wrap"), 1.0);  // remembered
  EXPECT_FALSE(repository.find("pen"));                               // remembered as missing
  // The batch writes the pen and the mug, then names the mug twice: all of it rolls back.
  EXPECT_THROW(repository.apply_all(
                   {add_counts("pen", {{"tripod", 1}}), add_counts("mug", {{"medium_wrap", 5}}),
                    add_counts("MUG", {{"lateral", 1}})},
                   false),
               Error);
  EXPECT_DOUBLE_EQ(count_of(repository, "mug", "medium_wrap"), 1.0);
  EXPECT_FALSE(repository.find("pen"));
}

TEST(AffordanceReadCache, KeepsAnEntryUntilTheDatabaseChangesAndStaysBounded) {
  sqlite::Database db(":memory:");
  db.execute("CREATE TABLE t (x INTEGER)");
  AffordanceReadCache cache;
  EXPECT_EQ(cache.find(db, "a"), nullptr);
  ObjectAffordance object;
  object.name = "A";
  cache.store("a", object);
  ASSERT_NE(cache.find(db, "a"), nullptr);
  EXPECT_EQ((*cache.find(db, "a"))->name, "A");
  db.execute("INSERT INTO t VALUES (1)");
  EXPECT_EQ(cache.find(db, "a"), nullptr);

  cache.store("a", object);
  for (std::size_t i = 1; i < AffordanceReadCache::kCapacity; ++i) {
    cache.store("missing-" + std::to_string(i), std::nullopt);
  }
  EXPECT_NE(cache.find(db, "a"), nullptr) << "full, not yet over";
  cache.store("one-more", std::nullopt);
  EXPECT_EQ(cache.find(db, "a"), nullptr) << "past its capacity the cache starts over";
  EXPECT_NE(cache.find(db, "one-more"), nullptr);
}

}  // namespace
}  // namespace grasp
