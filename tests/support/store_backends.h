#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "postgres.h"
#include "store_connection.h"
#include "temp_dir.h"

// The storage suite runs on both back ends: an SQLite file, and a fresh database of the throwaway
// PostgreSQL cluster that ctest's `postgres` fixture starts (tests/support/postgres_cluster.sh,
// its folder in GRASP_TEST_POSTGRES). Without the cluster the PostgreSQL cases skip and say why.
namespace grasp::test {

enum class Backend { kSqlite, kPostgres };

inline std::string backend_name(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::kSqlite ? "sqlite" : "postgres";
}

// The cluster's URL, or nullopt with `why` set.
inline std::optional<std::string> postgres_cluster_url(std::string& why) {
  const char* dir = std::getenv("GRASP_TEST_POSTGRES");
  if (!dir || !*dir) {
    why =
        "GRASP_TEST_POSTGRES is not set: run the suite through ctest, which starts a throwaway "
        "PostgreSQL cluster";
    return std::nullopt;
  }
  std::ifstream url_file(std::string(dir) + "/url");
  std::string url;
  if (url_file >> url) return url;
  std::ifstream skip_file(std::string(dir) + "/skip");
  std::getline(skip_file, why);
  if (why.empty()) why = "the PostgreSQL cluster did not start (see " + std::string(dir) + ")";
  return std::nullopt;
}

// A new, empty database of the cluster at `cluster_url`: its URL.
inline std::string fresh_postgres_database(const std::string& cluster_url) {
  static std::atomic<int> created{0};
  const std::string name = "store_" + std::to_string(getpid()) + "_" + std::to_string(++created);
  postgres::Database admin(cluster_url);
  admin.execute("CREATE DATABASE " + name);
  return cluster_url.substr(0, cluster_url.rfind('/') + 1) + name;
}

// A test's database on its back end. connect() opens another connection to the same database,
// as a second process or replica would.
class StoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::kSqlite) {
      location_ = dir_.file("store.sqlite");
      return;
    }
    std::string why;
    const auto cluster = postgres_cluster_url(why);
    if (!cluster) GTEST_SKIP() << why;
    location_ = fresh_postgres_database(*cluster);
  }

  std::shared_ptr<StoreConnection> connect(bool seed = false) const {
    return std::make_shared<StoreConnection>(location_, StoreConnection::Options{seed});
  }
  const std::string& location() const { return location_; }

 private:
  TempDir dir_;
  std::string location_;
};

}  // namespace grasp::test
