// resolve_static_file: what a URL path may reach under the static folder.
#include "static_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "temp_dir.h"

namespace grasp::api {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

class StaticFilesTest : public ::testing::Test {
 protected:
  StaticFilesTest() {
    root_ = dir_.path() / "static";
    write(root_ / "index.html", "<html>");
    write(root_ / "js" / "app.js", "1;");
    write(root_ / "docs" / "index.html", "docs");
    write(dir_.path() / "secret.txt", "secret");
    write(dir_.path() / "static-evil" / "x.txt", "sibling");  // shares the prefix "static"
    fs::create_directory_symlink(dir_.path(), root_ / "up");
    fs::create_symlink(dir_.path() / "secret.txt", root_ / "leak.txt");
    fs::create_symlink(root_ / "js" / "app.js", root_ / "alias.js");  // stays inside
  }
  std::optional<std::string> resolve(const std::string& path) {
    return resolve_static_file(root_.string(), path);
  }

  test::TempDir dir_;
  fs::path root_;
};

TEST_F(StaticFilesTest, ServesFilesAndIndexes) {
  EXPECT_EQ(resolve("/"), fs::canonical(root_ / "index.html").string());
  EXPECT_EQ(resolve("/js/app.js"), fs::canonical(root_ / "js" / "app.js").string());
  EXPECT_EQ(resolve("/docs/"), fs::canonical(root_ / "docs" / "index.html").string());
  EXPECT_EQ(resolve("/docs"), fs::canonical(root_ / "docs" / "index.html").string());
  EXPECT_EQ(resolve("/alias.js"), fs::canonical(root_ / "js" / "app.js").string());
}

TEST_F(StaticFilesTest, NothingOutsideTheFolder) {
  for (const char* path :
       {"/../secret.txt", "/js/../../secret.txt", "/./../secret.txt", "/..",
        "/../static-evil/x.txt", "/leak.txt", "/up/secret.txt", "/up/static/../secret.txt",
        "//etc/passwd", "/missing.html", "", "secret.txt", "/js/"}) {
    EXPECT_FALSE(resolve(path)) << path;
  }
  EXPECT_FALSE(resolve(std::string("/index.html\0.png", 16)));
  EXPECT_FALSE(resolve_static_file((dir_.path() / "none").string(), "/index.html"));
}

TEST(StaticContentType, ByExtension) {
  EXPECT_STREQ(static_content_type("/a/index.html"), "text/html; charset=utf-8");
  EXPECT_STREQ(static_content_type("app.js"), "text/javascript; charset=utf-8");
  EXPECT_STREQ(static_content_type("style.css"), "text/css; charset=utf-8");
  EXPECT_STREQ(static_content_type("x.png"), "image/png");
  EXPECT_STREQ(static_content_type("x.svg"), "image/svg+xml");
  EXPECT_STREQ(static_content_type("README"), "application/octet-stream");
}

}  // namespace
}  // namespace grasp::api
