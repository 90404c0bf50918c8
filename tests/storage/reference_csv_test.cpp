// The reference implementation's own affordance files, ../shared/data/affordance/*.csv, import
// as they are into a seeded database.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "affordance_csv.h"
#include "affordance_service.h"
#include "grasp_taxonomy.h"
#include "seed_affordances.h"
#include "sql_affordance_repository.h"
#include "test_paths.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

class ReferenceCsvTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    path_ = fs::path(test::shared_dir()) / "data" / "affordance" / GetParam();
    if (!fs::exists(path_)) {
      GTEST_SKIP() << path_ << " is absent: the reference CSVs live in ../shared beside the "
                   << "checkout, which this machine does not have";
    }
  }
  fs::path path_;
};

TEST_P(ReferenceCsvTest, ImportsAsItIsIntoASeededDatabase) {
  const std::string csv = read(path_);
  const auto columns = parse_affordance_csv(csv);
  ASSERT_EQ(columns.size(), 19u);
  ASSERT_EQ(columns[0].values.size(), 12u) << "the reference files use 12 grasp types";

  SqlAffordanceRepository repository(":memory:");
  AffordanceService service(repository);
  const std::int64_t before = service.revision();
  const ImportSummary summary = service.import_csv(csv, false);
  EXPECT_EQ(summary.objects, 19u);
  EXPECT_EQ(summary.grasp_types, 12u);
  EXPECT_EQ(summary.revision, before + 1);

  // Every column reads back as written, keyed by our ids, and the seeded objects the file does
  // not name are still there.
  for (const auto& column : columns) {
    const ObjectAffordance object = service.get(column.object);
    ASSERT_TRUE(object.distribution) << column.object;
    for (const auto& [grasp, value] : column.values) {
      const std::string id(find_grasp_type(grasp)->id);
      const auto it = object.distribution->find(id);
      if (value == 0.0) {
        EXPECT_EQ(it, object.distribution->end()) << column.object << " " << grasp;
      } else {
        ASSERT_NE(it, object.distribution->end()) << column.object << " " << grasp;
        EXPECT_DOUBLE_EQ(it->second, value) << column.object << " " << grasp;
      }
    }
  }
  EXPECT_TRUE(service.get("pencil").counts.size() > 0);
  EXPECT_EQ(service.list().size(), seed_affordances().size() + 19 - 9)
      << "9 of the file's objects (Mug, Apple, Knife, ...) are already in the seed";

  // Exporting and importing what was imported changes no affordance.
  const std::string exported = service.export_csv(AffordanceKind::kVaried);
  service.import_csv(exported, true);
  EXPECT_EQ(service.export_csv(AffordanceKind::kVaried), exported);
}

INSTANTIATE_TEST_SUITE_P(SharedData, ReferenceCsvTest,
                         ::testing::Values("arr_gtr_varied_affordance.csv",
                                           "arr_gtr_uniformal_affordance.csv"),
                         [](const auto& param_info) {
                           return param_info.param.find("varied") != std::string::npos
                                      ? "Varied"
                                      : "Uniformal";
                         });

}  // namespace
}  // namespace grasp
