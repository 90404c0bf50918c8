#include <gtest/gtest.h>

#include "expect_error.h"
#include "sqlite.h"

namespace grasp::sqlite {
namespace {

TEST(SqliteStatement, AReusedStatementStartsWithNoBindingsAndFromTheFirstRow) {
  Database db(":memory:");
  db.execute("CREATE TABLE t (x INTEGER); INSERT INTO t VALUES (1), (2), (3)");
  {
    Statement first(db, "SELECT ?1");
    first.bind(1, std::int64_t{5});
    ASSERT_TRUE(first.step());
    EXPECT_EQ(first.column_int(0), 5);
  }
  Statement again(db, "SELECT ?1");  // the cached one: its binding must be gone
  ASSERT_TRUE(again.step());
  EXPECT_TRUE(again.column_is_null(0));
  {
    Statement partly(db, "SELECT x FROM t ORDER BY x");
    ASSERT_TRUE(partly.step());  // left on its first row
  }
  Statement whole(db, "SELECT x FROM t ORDER BY x");
  int rows = 0;
  while (whole.step()) EXPECT_EQ(whole.column_int(0), ++rows);
  EXPECT_EQ(rows, 3);
}

TEST(SqliteStatement, TheSameSqlCanRunNestedInsideItself) {
  Database db(":memory:");
  db.execute("CREATE TABLE t (x INTEGER); INSERT INTO t VALUES (1), (2)");
  Statement outer(db, "SELECT x FROM t WHERE x >= ?1 ORDER BY x");
  outer.bind(1, std::int64_t{1});
  std::vector<std::int64_t> seen;
  while (outer.step()) {
    Statement inner(db, "SELECT x FROM t WHERE x >= ?1 ORDER BY x");
    inner.bind(1, outer.column_int(0));
    while (inner.step()) seen.push_back(10 * outer.column_int(0) + inner.column_int(0));
  }
  EXPECT_EQ(seen, (std::vector<std::int64_t>{11, 12, 22}));
}

TEST(SqliteStatement, AStatementThatFailedRunsAgainAfterwards) {
  Database db(":memory:");
  db.execute("CREATE TABLE t (x INTEGER UNIQUE); INSERT INTO t VALUES (1)");
  const char* insert = "INSERT INTO t VALUES (?1)";
  EXPECT_GRASP_ERROR(Statement(db, insert).bind(1, std::int64_t{1}).run(), ErrorCode::kInternal,
                     "UNIQUE");
  Statement(db, insert).bind(1, std::int64_t{2}).run();
  Statement count(db, "SELECT COUNT(*) FROM t");
  ASSERT_TRUE(count.step());
  EXPECT_EQ(count.column_int(0), 2);
  EXPECT_EQ(db.total_changes(), 2);  // the first INSERT, in execute(), and this one
}

TEST(SqliteStatement, SqlWithNoStatementInItIsAnError) {
  Database db(":memory:");
  EXPECT_GRASP_ERROR(Statement(db, "  -- nothing here"), ErrorCode::kInternal, "no SQL statement");
  Statement(db, "SELECT 1").step();  // the connection is still usable
}

}  // namespace
}  // namespace grasp::sqlite
