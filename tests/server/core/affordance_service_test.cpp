// The affordance service over the real SQLite repository on :memory:: validation, and that a
// refused edit leaves the database as it was.
#include "affordance_service.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "expect_error.h"
#include "sql_affordance_repository.h"

namespace grasp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class AffordanceServiceTest : public ::testing::Test {
 protected:
  ObjectEdit counts_edit(const std::string& name, NamedValues counts) {
    ObjectEdit edit;
    edit.name = name;
    edit.counts = std::move(counts);
    return edit;
  }

  // The database before a write that must fail, to compare with after it.
  std::string snapshot() const {
    return service_.export_csv(AffordanceKind::kVaried) + "@" + std::to_string(service_.revision());
  }

  SqlAffordanceRepository repository_{":memory:", SqlAffordanceRepository::Options{false}};
  AffordanceService service_{repository_};
};

TEST_F(AffordanceServiceTest, PutCreatesWithResolvedGraspNames) {
  const WriteResult result =
      service_.put(counts_edit(" Mug ", {{"MediumWrap", 3}, {"Thumb-2 finger", 1}}), {});
  EXPECT_TRUE(result.created);
  EXPECT_EQ(result.object.name, "Mug") << "names are trimmed";
  EXPECT_EQ(result.object.counts,
            (GraspDistribution{{"medium_wrap", 3}, {"prismatic_2_finger", 1}}));
  EXPECT_EQ(service_.get("mug").name, "Mug");
}

TEST_F(AffordanceServiceTest, ZeroCountsAreDroppedNotStored) {
  const auto object = service_.put(counts_edit("mug", {{"tripod", 0}, {"lateral", 2}}), {}).object;
  EXPECT_EQ(object.counts, (GraspDistribution{{"lateral", 2}}));
}

TEST_F(AffordanceServiceTest, BadValuesAreRefusedNamingTheProblemAndWriteNothing) {
  service_.put(counts_edit("mug", {{"tripod", 1}}), {});
  const std::string before = snapshot();
  const auto refused = [&](NamedValues counts, const std::string& text) {
    EXPECT_GRASP_ERROR(service_.put(counts_edit("mug", std::move(counts)), {}),
                       ErrorCode::kInvalidInput, text);
    EXPECT_EQ(snapshot(), before);
  };
  refused({{"Spock Grip", 1}}, "unknown grasp type 'Spock Grip'");
  refused({{"tripod", -1}}, "negative");
  refused({{"tripod", kNaN}}, "not finite");
  refused({{"tripod", kInf}}, "not finite");
  refused({{"tripod", 0}, {"lateral", 0}}, "at least one grasp type above zero");
  refused({}, "at least one grasp type above zero");
  refused({{"tripod", 2e9}}, "over 1e9");
  refused({{"MediumWrap", 1}, {"medium_wrap", 2}}, "given twice");
  refused({{"tripod", 1}, {"lateral", -2}}, "'lateral' is negative");
}

TEST_F(AffordanceServiceTest, BadNamesAreRefused) {
  EXPECT_GRASP_ERROR(service_.put(counts_edit("  ", {{"tripod", 1}}), {}), ErrorCode::kInvalidInput,
                     "empty");
  EXPECT_GRASP_ERROR(service_.put(counts_edit(std::string(101, 'a'), {{"tripod", 1}}), {}),
                     ErrorCode::kInvalidInput, "longer than 100");
  EXPECT_GRASP_ERROR(service_.put(counts_edit("mu\ng", {{"tripod", 1}}), {}),
                     ErrorCode::kInvalidInput, "control character");
  EXPECT_GRASP_ERROR(service_.put(counts_edit("-_-", {{"tripod", 1}}), {}),
                     ErrorCode::kInvalidInput, "only spaces and punctuation");
  EXPECT_EQ(service_.revision(), 0);
}

// A name may not begin with a combining mark or a variation selector: it would join whatever is
// shown before it, and one of only such marks shows as nothing. One written before the rule can
// still be deleted.
TEST_F(AffordanceServiceTest, ANameBeginningWithACombiningMarkIsRefusedButCanBeDeleted) {
  for (const char* name : {"\xcc\x81mug", "\xef\xb8\x8f",
                           "\xf3\xa0\x84\x80"
                           "cup",
                           "\xf0\x9f\x8f\xbb"
                           "cup"}) {
    EXPECT_GRASP_ERROR(service_.put(counts_edit(name, {{"tripod", 1}}), {}),
                       ErrorCode::kInvalidInput, "begins with a combining mark");
  }
  ObjectEdit alias = counts_edit("mug", {{"tripod", 1}});
  alias.aliases = std::vector<std::string>{
      "\xcc\x81"
      "cup"};
  EXPECT_GRASP_ERROR(service_.put(alias, {}), ErrorCode::kInvalidInput,
                     "alias begins with a combining mark");
  EXPECT_EQ(service_.revision(), 0);
  // A mark inside a name is a letter's: "cafe" + U+0301 is "café".
  EXPECT_NO_THROW(service_.put(counts_edit("cafe\xcc\x81", {{"tripod", 1}}), {}));
  // A skin tone after its emoji is part of it (U+1F44D U+1F3FD).
  EXPECT_NO_THROW(
      service_.put(counts_edit("\xf0\x9f\x91\x8d\xf0\x9f\x8f\xbd", {{"tripod", 1}}), {}));
  ObjectChange legacy;
  legacy.name = "\xcc\x81old";
  legacy.counts = GraspDistribution{{"tripod", 1.0}};
  repository_.apply(legacy);
  TaskChange legacy_task;
  legacy_task.object = "cafe\xcc\x81";
  legacy_task.task = "\xcc\x81pour";
  legacy_task.distribution = GraspDistribution{{"tripod", 1.0}};
  repository_.apply_task(legacy_task);
  EXPECT_NO_THROW(service_.remove_task("cafe\xcc\x81", "\xcc\x81pour", {}));
  EXPECT_NO_THROW(service_.remove("\xcc\x81old", {}));
  EXPECT_FALSE(repository_.find("\xcc\x81old"));
  // An invisible character before the mark does not hide it (U+200B, U+FEFF).
  for (const char* hidden : {"\xe2\x80\x8b\xcc\x81x", "\xef\xbb\xbf\xcc\x81y"}) {
    EXPECT_GRASP_ERROR(service_.put(counts_edit(hidden, {{"tripod", 1}}), {}),
                       ErrorCode::kInvalidInput, "begins with a combining mark");
  }
  // In a CSV the refusal says where the name is.
  EXPECT_GRASP_ERROR(service_.import_csv(",pen,\xcc\x81"
                                         "cup\ntripod,1,1\n",
                                         false, {}),
                     ErrorCode::kInvalidInput, "CSV line 1: column 3: object name begins");
  // A task's line is its row's, after a header whose quoted corner cell spans two lines.
  EXPECT_GRASP_ERROR(service_.import_csv("\"\n\",mug\ntask,\xcc\x81"
                                         "pour\ntripod,1\n",
                                         false, {}),
                     ErrorCode::kInvalidInput, "CSV line 3: column 2: task begins");
}

TEST_F(AffordanceServiceTest, ANewObjectNeedsAnAffordance) {
  ObjectEdit edit;
  edit.name = "mug";
  edit.aliases = std::vector<std::string>{"cup"};
  EXPECT_GRASP_ERROR(service_.put(edit, {}), ErrorCode::kInvalidInput, "a new object needs");
  edit.rename_to = "beaker";
  EXPECT_GRASP_ERROR(service_.put(edit, {}), ErrorCode::kNotFound, "to rename");
  EXPECT_EQ(service_.revision(), 0);
}

TEST_F(AffordanceServiceTest, AnExistingObjectMayChangeOnlyItsAliases) {
  service_.put(counts_edit("mug", {{"tripod", 1}}), {});
  ObjectEdit edit;
  edit.name = "mug";
  edit.aliases = std::vector<std::string>{"cup", "CUP", "mug", " beaker "};
  const auto mug = service_.put(edit, {}).object;
  // Duplicates by name_key and the object's own name are dropped, the rest trimmed.
  EXPECT_EQ(mug.aliases, (std::vector<std::string>{"beaker", "cup"}));
  EXPECT_EQ(mug.counts, (GraspDistribution{{"tripod", 1}}));
}

TEST_F(AffordanceServiceTest, AnExplicitAffordanceIsSetAndCleared) {
  service_.put(counts_edit("mug", {{"tripod", 1}}), {});
  ObjectEdit edit;
  edit.name = "mug";
  edit.distribution = std::optional<NamedValues>(NamedValues{{"Lateral", 3}, {"tripod", 1}});
  auto mug = service_.put(edit, {}).object;
  ASSERT_TRUE(mug.distribution);
  EXPECT_DOUBLE_EQ(affordance_of(mug, AffordanceKind::kVaried).at("lateral"), 0.75);
  edit.distribution = std::optional<NamedValues>(std::nullopt);
  mug = service_.put(edit, {}).object;
  EXPECT_FALSE(mug.distribution);
  EXPECT_DOUBLE_EQ(affordance_of(mug, AffordanceKind::kVaried).at("tripod"), 1.0);
}

TEST_F(AffordanceServiceTest, ObservationsBuildTheAffordance) {
  service_.add_observations("Spoon", {{"tripod", 3}}, {});
  const auto spoon = service_.add_observations("Spoon", {{"Tripod", 1}, {"lateral", 4}}, {}).object;
  EXPECT_EQ(spoon.counts, (GraspDistribution{{"lateral", 4}, {"tripod", 4}}));
  EXPECT_EQ(service_.revision(), 2);
  const std::string before = snapshot();
  EXPECT_GRASP_ERROR(service_.add_observations("spoon", {{"tripod", 0}}, {}),
                     ErrorCode::kInvalidInput, "above zero");
  EXPECT_GRASP_ERROR(service_.add_observations("spoon", {{"tripod", -3}}, {}),
                     ErrorCode::kInvalidInput, "above zero");
  EXPECT_GRASP_ERROR(service_.add_observations("spoon", {{"tripod", kNaN}}, {}),
                     ErrorCode::kInvalidInput, "above zero");
  EXPECT_GRASP_ERROR(service_.add_observations("spoon", {{"tripod", kInf}}, {}),
                     ErrorCode::kInvalidInput, "not finite");
  EXPECT_GRASP_ERROR(service_.add_observations("spoon", {}, {}), ErrorCode::kInvalidInput,
                     "no observations");
  EXPECT_GRASP_ERROR(service_.add_observations("spoon", {{"karate chop", 1}}, {}),
                     ErrorCode::kInvalidInput, "karate chop");
  EXPECT_EQ(snapshot(), before);
}

TEST_F(AffordanceServiceTest, GetAndRemoveOfAMissingObjectAreNotFound) {
  EXPECT_GRASP_ERROR(service_.get("ghost"), ErrorCode::kNotFound, "ghost");
  EXPECT_GRASP_ERROR(service_.remove("ghost", {}), ErrorCode::kNotFound, "ghost");
}

TEST_F(AffordanceServiceTest, ImportSetsEachColumnAsTheObjectsDistribution) {
  service_.put(counts_edit("mug", {{"tripod", 1}}), {});
  const ImportSummary summary =
      service_.import_csv(",Mug,Pen\nMediumWrap,3,0\nTripod,1,1\n", false);
  EXPECT_EQ(summary.objects, 2u);
  EXPECT_EQ(summary.grasp_types, 2u);
  EXPECT_EQ(summary.revision, 2);
  const auto mug = service_.get("mug");
  ASSERT_TRUE(mug.distribution);
  EXPECT_EQ(*mug.distribution, (GraspDistribution{{"medium_wrap", 3}, {"tripod", 1}}));
  EXPECT_EQ(mug.counts, (GraspDistribution{{"tripod", 1}})) << "counts are kept";
  EXPECT_EQ(*service_.get("pen").distribution, (GraspDistribution{{"tripod", 1}}));
}

TEST_F(AffordanceServiceTest, ImportWithReplaceDeletesTheRest) {
  service_.put(counts_edit("mug", {{"tripod", 1}}), {});
  service_.put(counts_edit("glass", {{"tripod", 1}}), {});
  service_.import_csv(",Pen\ntripod,1\n", true);
  ASSERT_EQ(service_.list().size(), 1u);
  EXPECT_EQ(service_.list()[0].name, "Pen");
}

TEST_F(AffordanceServiceTest, AFailingImportChangesNothing) {
  service_.put(counts_edit("mug", {{"tripod", 1}}), {});
  ObjectEdit alias;
  alias.name = "mug";
  alias.aliases = std::vector<std::string>{"cup"};
  service_.put(alias, {});
  const std::string before = snapshot();
  EXPECT_GRASP_ERROR(service_.import_csv(",Pen,Glass\ntripod,1,x\n", true),
                     ErrorCode::kInvalidInput, "CSV line 2");
  EXPECT_GRASP_ERROR(service_.import_csv(",Pen\ntripod,1e10\n", true), ErrorCode::kInvalidInput,
                     "over 1e9");
  // "Cup" is the mug's alias: a column may not write to an object through it.
  EXPECT_GRASP_ERROR(service_.import_csv(",Pen,Mug,Cup\ntripod,1,1,1\n", true),
                     ErrorCode::kConflict, "nothing was imported");
  EXPECT_GRASP_ERROR(
      service_.import_csv(std::string(",") + std::string(101, 'x') + "\ntripod,1\n", true),
      ErrorCode::kInvalidInput, "longer than 100");
  EXPECT_EQ(snapshot(), before);
  EXPECT_FALSE(repository_.find("pen"));
}

TEST_F(AffordanceServiceTest, ExportThenImportRoundTrips) {
  service_.put(counts_edit("mug", {{"medium_wrap", 3}, {"tripod", 1}}), {});
  service_.put(counts_edit("Spray bottle, large", {{"medium_wrap", 1}, {"lateral", 2}}), {});
  ObjectEdit explicit_edit;
  explicit_edit.name = "pen";
  explicit_edit.distribution =
      std::optional<NamedValues>(NamedValues{{"writing_tripod", 0.7}, {"tripod", 0.3}});
  service_.put(explicit_edit, {});
  const std::string csv = service_.export_csv(AffordanceKind::kVaried);

  SqlAffordanceRepository other_repository(":memory:", SqlAffordanceRepository::Options{false});
  AffordanceService other(other_repository);
  EXPECT_EQ(other.import_csv(csv, true).objects, 3u);
  EXPECT_EQ(other.export_csv(AffordanceKind::kVaried), csv);
  for (const auto& object : service_.list()) {
    const auto expected = affordance_of(object, AffordanceKind::kVaried);
    const auto actual = affordance_of(other.get(object.name), AffordanceKind::kVaried);
    ASSERT_EQ(actual.size(), expected.size()) << object.name;
    for (const auto& [grasp, p] : expected) EXPECT_NEAR(actual.at(grasp), p, 1e-8) << grasp;
  }
}

}  // namespace
}  // namespace grasp
