// Opening a database file: a file with corrupt pages, or one that is not a database, is refused
// at open with a message saying which file and what to do, instead of opening "healthy" and
// failing every query later.
#include <gtest/gtest.h>

#include <fstream>

#include "expect_error.h"
#include "sqlite.h"
#include "store_connection.h"
#include "temp_dir.h"

namespace grasp {
namespace {

// Overwrites the cell pointers of the objects table's root page (past its 8-byte b-tree page
// header; the file header on page 1 stays intact): SQLite still opens the file and counts the
// rows, but every row it reads through those pointers is garbage.
void corrupt_objects_page(const std::string& path) {
  std::int64_t page = 0, page_size = 0;
  {
    sqlite::Database db(path);
    sqlite::Statement root(db, "SELECT rootpage FROM sqlite_master WHERE name = 'objects'");
    ASSERT_TRUE(root.step());
    page = root.column_int(0);
    sqlite::Statement size(db, "PRAGMA page_size");
    ASSERT_TRUE(size.step());
    page_size = size.column_int(0);
  }
  ASSERT_GT(page, 1);
  std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
  file.seekp((page - 1) * page_size + 8);
  const std::string garbage(32, '\xFF');
  file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  ASSERT_TRUE(file.good());
}

TEST(StoreConnection, AFileWithCorruptPagesIsRefusedAtOpenSayingWhatToDo) {
  test::TempDir dir;
  const std::string path = dir.file("affordances.db");
  { StoreConnection seeded(path); }
  corrupt_objects_page(path);
  EXPECT_GRASP_ERROR(StoreConnection{path}, ErrorCode::kUnavailable, path + " is corrupt");
  EXPECT_GRASP_ERROR(StoreConnection{path}, ErrorCode::kUnavailable, "quick_check");
  EXPECT_GRASP_ERROR(StoreConnection{path}, ErrorCode::kUnavailable, "restore a backup");
  EXPECT_GRASP_ERROR(StoreConnection{path}, ErrorCode::kUnavailable,
                     "sqlite3 " + path + " \".recover\"");
}

TEST(StoreConnection, AFileThatIsNotADatabaseIsRefusedNamingIt) {
  test::TempDir dir;
  const std::string path = dir.file("notes.db");
  std::ofstream(path) << std::string(4096, 'x');
  EXPECT_GRASP_ERROR(StoreConnection{path}, ErrorCode::kUnavailable,
                     path + " is not a SQLite database");
}

TEST(StoreConnection, AHealthyFileOpensAgainWithItsData) {
  test::TempDir dir;
  const std::string path = dir.file("affordances.db");
  { StoreConnection seeded(path); }
  StoreConnection again(path);
  EXPECT_EQ(again.integrity_check(), "ok");
}

}  // namespace
}  // namespace grasp
