#include "sql_annotation_repository.h"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <utility>

#include "error.h"
#include "expect_error.h"
#include "migrations.h"
#include "name_key.h"
#include "sql_affordance_repository.h"
#include "sql_model_repositories.h"
#include "sqlite.h"
#include "store_backends.h"
#include "store_connection.h"
#include "temp_dir.h"

namespace grasp {
namespace {

Annotation label(const std::string& object, const std::string& grasp, const std::string& subject) {
  Annotation a;
  a.object = object;
  a.grasp = grasp;
  a.subject = subject;
  a.source = "test";
  a.image_sha256 = std::string(64, 'a');
  a.feature_model = "colour-test-model";
  a.features = {0.25f, 0.5f, 1.0f};
  a.classifier = {{"medium_wrap", 0.7}, {"power_sphere", 0.3}};
  return a;
}

Annotation with_purpose(Annotation a, AnnotationPurpose purpose) {
  a.purpose = purpose;
  return a;
}

ObjectChange counts_of(const std::string& object, GraspDistribution counts) {
  ObjectChange change;
  change.name = object;
  change.counts = std::move(counts);
  change.create_if_missing = true;
  return change;
}

// Annotations and the objects they count toward, on either back end.
class AnnotationStoreTest : public test::StoreTest {
 protected:
  void SetUp() override {
    StoreTest::SetUp();
    if (IsSkipped()) return;
    connection_ = connect();
    objects_ = std::make_unique<SqlAffordanceRepository>(connection_);
    annotations_ = std::make_unique<SqlAnnotationRepository>(connection_);
  }
  // From now on the database refuses to insert an annotation of `grasp` (a trigger), as a full
  // disk or a lost connection would fail a write part-way through its transaction.
  void refuse_inserts_of(const std::string& grasp) {
    const bool sqlite = GetParam() == test::Backend::kSqlite;
    connection_->with([&](sql::Database& db) {
      if (sqlite) {
        db.execute(
            "CREATE TEMP TRIGGER refuse_grasp BEFORE INSERT ON annotations WHEN NEW.grasp = '" +
            grasp + "' BEGIN SELECT RAISE(ABORT, 'refused'); END");
        return;
      }
      db.execute(
          "CREATE FUNCTION refuse() RETURNS trigger LANGUAGE plpgsql AS "
          "$$ BEGIN RAISE EXCEPTION 'refused'; END $$; "
          "CREATE TRIGGER refuse_grasp BEFORE INSERT ON annotations FOR EACH ROW "
          "WHEN (NEW.grasp = '" +
          grasp + "') EXECUTE FUNCTION refuse()");
    });
  }

  std::shared_ptr<StoreConnection> connection_;
  std::unique_ptr<SqlAffordanceRepository> objects_;
  std::unique_ptr<SqlAnnotationRepository> annotations_;
};

TEST_P(AnnotationStoreTest, AnAnnotationAddsItsCountAndADeleteTakesItBack) {
  const Annotation first = annotations_->add(label("widget", "medium_wrap", "alice"));
  annotations_->add(label("widget", "medium_wrap", "bob"));
  const Annotation third = annotations_->add(label("widget", "tripod", "bob"));
  EXPECT_EQ(objects_->find("widget")->counts,
            (GraspDistribution{{"medium_wrap", 2.0}, {"tripod", 1.0}}));

  EXPECT_TRUE(annotations_->remove(first.id));
  EXPECT_TRUE(annotations_->remove(third.id));
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));
  EXPECT_FALSE(annotations_->remove(third.id));  // already gone: nothing changes
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));
  EXPECT_EQ(annotations_->count({}), 1u);
}

TEST_P(AnnotationStoreTest, EveryWriteBumpsTheRevision) {
  const auto before = objects_->revision();
  const Annotation a = annotations_->add(label("widget", "medium_wrap", "alice"));
  EXPECT_EQ(objects_->revision(), before + 1);
  annotations_->remove(a.id);
  EXPECT_EQ(objects_->revision(), before + 2);
}

Annotation from(const std::string& source, const std::string& grasp) {
  Annotation a = label("widget", grasp, "label-studio-user-7");
  a.source = source;
  return a;
}

// Structure, item 12: a Label Studio annotation replaced is one transaction, counts included.
TEST_P(AnnotationStoreTest, ReplacingASourceMovesItsCountInOneRevision) {
  annotations_->add(from("label-studio:41", "medium_wrap"));
  annotations_->add(from("label-studio:42", "medium_wrap"));
  const auto before = objects_->revision();
  const Annotation replaced = annotations_->replace_source(from("label-studio:41", "tripod"));
  EXPECT_EQ(objects_->revision(), before + 1);
  EXPECT_EQ(objects_->find("widget")->counts,
            (GraspDistribution{{"medium_wrap", 1.0}, {"tripod", 1.0}}));
  AnnotationFilter filter;
  filter.sources = {"label-studio:41"};
  const auto listed = annotations_->list(filter);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].id, replaced.id);
  EXPECT_EQ(listed[0].grasp, "tripod");
  // Nothing to replace: an add.
  annotations_->replace_source(from("label-studio:43", "tripod"));
  EXPECT_EQ(objects_->find("widget")->counts,
            (GraspDistribution{{"medium_wrap", 1.0}, {"tripod", 2.0}}));
}

TEST_P(AnnotationStoreTest, AReplacementThatFailsToInsertKeepsTheOldAnnotationAndCount) {
  annotations_->add(from("label-studio:41", "medium_wrap"));
  const auto before = objects_->revision();
  // The insert fails after the delete ran, inside the same transaction.
  refuse_inserts_of("tripod");
  EXPECT_THROW(annotations_->replace_source(from("label-studio:41", "tripod")), Error);
  EXPECT_EQ(objects_->revision(), before);
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));
  AnnotationFilter filter;
  filter.sources = {"label-studio:41"};
  const auto listed = annotations_->list(filter);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].grasp, "medium_wrap");
}

// A batch (a video's frames, a Label Studio event) is one transaction and one revision; when one
// of its inserts fails, nothing of it is stored and the replaced annotations stay.
TEST_P(AnnotationStoreTest, ABatchOfReplacementsIsStoredWholeOrNotAtAll) {
  annotations_->add(from("label-studio:41", "medium_wrap"));
  auto before = objects_->revision();
  const auto stored = annotations_->replace_sources(
      {from("label-studio:41", "power_sphere"), from("label-studio:42", "power_sphere")});
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[1].source, "label-studio:42");
  EXPECT_EQ(objects_->revision(), before + 1);
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"power_sphere", 2.0}}));

  refuse_inserts_of("tripod");
  before = objects_->revision();
  EXPECT_THROW(annotations_->replace_sources({from("label-studio:41", "medium_wrap"),
                                              from("label-studio:43", "medium_wrap"),
                                              from("label-studio:42", "tripod")}),
               Error);
  EXPECT_EQ(objects_->revision(), before);
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"power_sphere", 2.0}}));
  EXPECT_EQ(annotations_->count({}), 2u);
  AnnotationFilter filter;
  filter.sources = {"label-studio:43"};
  EXPECT_TRUE(annotations_->list(filter).empty());
  // A removal in a batch that fails is undone with it; in one that holds, it is made.
  EXPECT_THROW(
      annotations_->replace_sources({from("label-studio:44", "tripod")}, {"label-studio:41"}),
      Error);
  EXPECT_EQ(annotations_->count({}), 2u);
  annotations_->replace_sources({from("label-studio:44", "power_sphere")}, {"label-studio:41"});
  EXPECT_EQ(objects_->revision(), before + 1);
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"power_sphere", 2.0}}));
}

TEST_P(AnnotationStoreTest, RemovingASourceTakesEachCountOutAndNothingIsNoRevision) {
  annotations_->add(from("label-studio:41", "medium_wrap"));
  annotations_->add(from("label-studio:41", "tripod"));
  annotations_->add(from("label-studio:42", "tripod"));
  const auto before = objects_->revision();
  EXPECT_EQ(annotations_->remove_source("label-studio:41"), 2u);
  EXPECT_EQ(objects_->revision(), before + 1);
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"tripod", 1.0}}));
  EXPECT_EQ(annotations_->remove_source("label-studio:41"), 0u);
  EXPECT_EQ(objects_->revision(), before + 1);
}

TEST_P(AnnotationStoreTest, WhatIsStoredComesBackWithFeaturesAndClassifier) {
  Annotation a = label("Coffee Mug", "medium_wrap", "alice");
  a.image = std::string("\x89PNG\0bytes", 10);
  a.mirrored_features = {0.75f, 0.5f, -1.0f};
  const Annotation stored = annotations_->add(a);
  const auto read = annotations_->get(stored.id);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->object, "Coffee Mug");
  EXPECT_EQ(read->features, a.features);
  EXPECT_EQ(read->mirrored_features, a.mirrored_features);
  EXPECT_TRUE(annotations_->get(annotations_->add(label("mug", "tripod", "bob")).id)
                  ->mirrored_features.empty());  // none stored: NULL, read back as none
  EXPECT_EQ(read->classifier, a.classifier);
  EXPECT_EQ(read->image, a.image);
  EXPECT_FALSE(read->created_at.empty());
  EXPECT_FALSE(annotations_->get(stored.id + 100));
}

TEST_P(AnnotationStoreTest, AnAliasNamesTheSameObject) {
  ObjectChange mug;
  mug.name = "mug";
  mug.aliases = std::vector<std::string>{"cup"};
  mug.counts = GraspDistribution{{"medium_wrap", 1.0}};
  objects_->apply(mug);
  const Annotation a = annotations_->add(label("cup", "fixed_hook", "alice"));
  EXPECT_EQ(a.object, "mug");
  EXPECT_EQ(objects_->find("mug")->counts.at("fixed_hook"), 1.0);
}

TEST_P(AnnotationStoreTest, FiltersSelectBySubjectSourceAndObject) {
  annotations_->add(label("widget", "medium_wrap", "alice"));
  annotations_->add(label("widget", "tripod", "bob"));
  annotations_->add(label("gadget", "tripod", "bob"));
  AnnotationFilter bob;
  bob.subjects = {"bob"};
  EXPECT_EQ(annotations_->count(bob), 2u);
  AnnotationFilter not_bob;
  not_bob.exclude_subjects = {"bob"};
  EXPECT_EQ(annotations_->count(not_bob), 1u);
  AnnotationFilter widget;
  widget.object = "WIDGET";
  EXPECT_EQ(annotations_->count(widget), 2u);
  AnnotationFilter page;
  page.limit = 1;
  page.offset = 1;
  ASSERT_EQ(annotations_->list(page).size(), 1u);
  EXPECT_EQ(annotations_->list(page)[0].object, "widget");  // newest first: gadget, then widget
  AnnotationFilter hostile;
  hostile.subjects = {"'; DROP TABLE annotations; --"};
  EXPECT_EQ(annotations_->count(hostile), 0u);
  EXPECT_EQ(annotations_->count({}), 3u);
}

TEST_P(AnnotationStoreTest, RebuildKeepsOnlyTheChosenSubjectsLabels) {
  annotations_->add(label("widget", "medium_wrap", "alice"));
  annotations_->add(label("widget", "tripod", "bob"));
  annotations_->add(label("widget", "tripod", "bob"));
  ObjectChange explicit_distribution;
  explicit_distribution.name = "widget";
  explicit_distribution.distribution = GraspDistribution{{"power_sphere", 1.0}};
  objects_->apply(explicit_distribution);

  AnnotationFilter others;
  others.exclude_subjects = {"alice"};
  const ObjectAffordance rebuilt = annotations_->rebuild_counts("widget", others, {});
  EXPECT_EQ(rebuilt.counts, (GraspDistribution{{"tripod", 2.0}}));
  EXPECT_FALSE(rebuilt.distribution);  // the labels are the affordance now
  try {
    annotations_->rebuild_counts("nothing", others, {});
    FAIL() << "rebuilt an object that does not exist";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  }
}

TEST_P(AnnotationStoreTest, ARebuildThatMatchesNoAnnotationLeavesTheObjectAsItWas) {
  annotations_->add(label("widget", "medium_wrap", "alice"));
  ObjectChange explicit_distribution;
  explicit_distribution.name = "widget";
  explicit_distribution.distribution = GraspDistribution{{"power_sphere", 1.0}};
  objects_->apply(explicit_distribution);
  const ObjectAffordance before = *objects_->find("widget");
  const std::int64_t revision = objects_->revision();

  AnnotationFilter nobody;
  nobody.subjects = {"nobody"};
  EXPECT_GRASP_ERROR(annotations_->rebuild_counts("widget", nobody, {}), ErrorCode::kConflict,
                     "no annotations match; the object is left as it was");
  const ObjectAffordance after = *objects_->find("widget");
  EXPECT_EQ(after.counts, before.counts);
  EXPECT_EQ(after.distribution, before.distribution);
  EXPECT_EQ(objects_->revision(), revision);

  // A stale ETag is the answer before what the filter finds, as for every conditional write.
  Precondition stale;
  stale.kind = Precondition::Kind::kRevision;
  stale.revision = revision - 1;
  EXPECT_GRASP_ERROR(annotations_->rebuild_counts("widget", nobody, stale),
                     ErrorCode::kPreconditionFailed, "reload it");
  Precondition absent;
  absent.kind = Precondition::Kind::kAbsent;
  AnnotationFilter evaluation;
  evaluation.purposes = {AnnotationPurpose::kEvaluation};
  EXPECT_GRASP_ERROR(annotations_->rebuild_counts("widget", evaluation, absent),
                     ErrorCode::kPreconditionFailed, "already exists (If-None-Match)");
  EXPECT_EQ(objects_->revision(), revision);
}

TEST_P(AnnotationStoreTest, DeletingTheObjectKeepsItsAnnotations) {
  const Annotation a = annotations_->add(label("widget", "medium_wrap", "alice"));
  objects_->remove("widget", {});
  EXPECT_TRUE(annotations_->get(a.id));
  EXPECT_TRUE(annotations_->remove(a.id));  // no object left to take the count from
}

// Labels outlive their object: one made again under that name lists them and rebuilds from them,
// but its counts are its own until a rebuild counts them, so deleting one takes nothing out.
TEST_P(AnnotationStoreTest, AnObjectMadeAgainTakesUpItsNamesLabels) {
  const Annotation a = annotations_->add(label("widget", "medium_wrap", "alice"));
  annotations_->add(with_purpose(label("Widget", "tripod", "bob"), AnnotationPurpose::kEvaluation));
  objects_->remove("widget", {});
  AnnotationFilter widget;
  widget.object = "widget";
  // No object of that name: the labels linked to none whose name is that name up to name_key(),
  // as a known object is found under any spelling (both were written as "widget").
  EXPECT_EQ(annotations_->count(widget), 2u);
  AnnotationFilter capital;
  capital.object = "Widget ";
  EXPECT_EQ(annotations_->count(capital), 2u);
  AnnotationFilter other;
  other.object = "widgets";
  EXPECT_EQ(annotations_->count(other), 0u);
  objects_->apply(counts_of("widget", {{"power_sphere", 5}}));
  EXPECT_EQ(annotations_->count(widget), 2u);
  EXPECT_TRUE(annotations_->remove(a.id));
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"power_sphere", 5}}));

  const Annotation b = annotations_->add(label("widget", "medium_wrap", "carol"));
  EXPECT_EQ(annotations_->rebuild_counts("widget", {}, {}).counts,
            (GraspDistribution{{"medium_wrap", 1}}));
  EXPECT_TRUE(annotations_->remove(b.id));
  EXPECT_FALSE(objects_->find("widget")) << "its last counted label gone, it has no affordance";
}

// Counts set by hand replace the labels' and a rebuild counts only the labels it matched: a
// label left out of the counts must not take a count out of them when it is deleted.
TEST_P(AnnotationStoreTest, DeletingALabelTakesOutOnlyACountItIsIn) {
  // Alice's grasp is bob's too, so a count taken out for her would take his.
  const Annotation alice = annotations_->add(label("widget", "tripod", "alice"));
  annotations_->add(label("widget", "tripod", "bob"));
  AnnotationFilter others;
  others.exclude_subjects = {"alice"};
  annotations_->rebuild_counts("widget", others, {});
  EXPECT_TRUE(annotations_->remove(alice.id));
  ASSERT_TRUE(objects_->find("widget")) << "bob's count went out with alice's label";
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"tripod", 1}}));

  const Annotation carol = annotations_->add(label("widget", "tripod", "carol"));
  objects_->apply(counts_of("widget", {{"tripod", 7}}));
  EXPECT_TRUE(annotations_->remove(carol.id));
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"tripod", 7}}));
}

// Labelling a video's frames again replaces them in one transaction: an object whose counts
// are those frames' alone must come through it with its aliases.
TEST_P(AnnotationStoreTest, ReplacingTheOnlyLabelsOfAnObjectKeepsTheObject) {
  Annotation frame = label("widget", "medium_wrap", "alice");
  frame.source = "video:1";
  annotations_->add(frame);
  ObjectChange aliases;
  aliases.name = "widget";
  aliases.aliases = std::vector<std::string>{"gizmo"};
  objects_->apply(aliases);
  frame.grasp = "tripod";
  annotations_->replace_source(frame);
  const auto widget = objects_->find("widget");
  ASSERT_TRUE(widget);
  EXPECT_EQ(widget->aliases, (std::vector<std::string>{"gizmo"}));
  EXPECT_EQ(widget->counts, (GraspDistribution{{"tripod", 1}}));
  EXPECT_EQ(annotations_->remove_source("video:1"), 1u);
  EXPECT_FALSE(objects_->find("widget"));
}

// Labelling one's test photos must not change the answers evaluated on them: only affordance
// labels move counts, create objects or change the revision (and with it every ETag).
TEST_P(AnnotationStoreTest, OnlyAffordanceLabelsMoveCountsOrCreateObjects) {
  annotations_->add(label("widget", "medium_wrap", "alice"));
  const auto revision = objects_->revision();
  const Annotation held_out = annotations_->add(
      with_purpose(label("widget", "tripod", "bob"), AnnotationPurpose::kEvaluation));
  const Annotation training = annotations_->add(
      with_purpose(label("coffee can", "tripod", "bob"), AnnotationPurpose::kTraining));
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));
  EXPECT_FALSE(objects_->find("coffee can")) << "a training label created an object";
  EXPECT_EQ(objects_->revision(), revision);
  EXPECT_EQ(held_out.purpose, AnnotationPurpose::kEvaluation);
  EXPECT_EQ(annotations_->get(training.id)->purpose, AnnotationPurpose::kTraining);
  EXPECT_EQ(annotations_->get(training.id)->object, "coffee can");

  // Filtered by purpose, and linked to their object when it exists.
  AnnotationFilter evaluation;
  evaluation.purposes = {AnnotationPurpose::kEvaluation};
  ASSERT_EQ(annotations_->list(evaluation).size(), 1u);
  EXPECT_EQ(annotations_->list(evaluation)[0].id, held_out.id);
  AnnotationFilter widget;
  widget.object = "widget";
  EXPECT_EQ(annotations_->count(widget), 2u);

  // Deleting them takes out nothing they did not add.
  EXPECT_TRUE(annotations_->remove(held_out.id));
  EXPECT_TRUE(annotations_->remove(training.id));
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));
  EXPECT_EQ(objects_->revision(), revision);
}

TEST_P(AnnotationStoreTest, ARebuildCountsOnlyTheAffordanceLabels) {
  annotations_->add(label("widget", "medium_wrap", "alice"));
  annotations_->add(with_purpose(label("widget", "tripod", "bob"), AnnotationPurpose::kEvaluation));
  annotations_->add(with_purpose(label("widget", "tripod", "bob"), AnnotationPurpose::kTraining));
  AnnotationFilter asks_for_all;
  asks_for_all.purposes = {AnnotationPurpose::kEvaluation, AnnotationPurpose::kTraining};
  EXPECT_EQ(annotations_->rebuild_counts("widget", {}, {}).counts,
            (GraspDistribution{{"medium_wrap", 1.0}}));
  EXPECT_GRASP_ERROR(annotations_->rebuild_counts("widget", asks_for_all, {}), ErrorCode::kConflict,
                     "no annotations match");
}

TEST_P(AnnotationStoreTest, ReplacingAHeldOutSourceWithAnAffordanceOneCountsOnlyTheNew) {
  Annotation first = with_purpose(from("label-studio:9", "tripod"), AnnotationPurpose::kEvaluation);
  annotations_->replace_source(first);
  EXPECT_FALSE(objects_->find("widget"));
  annotations_->replace_source(from("label-studio:9", "medium_wrap"));
  EXPECT_EQ(objects_->find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));
  annotations_->replace_source(
      with_purpose(from("label-studio:9", "tripod"), AnnotationPurpose::kEvaluation));
  EXPECT_FALSE(objects_->find("widget")) << "its one count went, and with it its affordance";
  EXPECT_EQ(annotations_->count({}), 1u);
}

TEST_P(AnnotationStoreTest, IdsAreNeverReused) {
  annotations_->add(label("widget", "tripod", "alice"));
  const Annotation last = annotations_->add(label("widget", "tripod", "bob"));
  ASSERT_TRUE(annotations_->remove(last.id));
  const Annotation next = annotations_->add(label("widget", "tripod", "carol"));
  EXPECT_GT(next.id, last.id) << "a deleted id was given to a new annotation";
}

TEST(AnnotationPurposeTest, NamesParseForgivinglyAndTrainingNeverReadsTheHeldOut) {
  EXPECT_EQ(parse_annotation_purpose("Evaluation"), AnnotationPurpose::kEvaluation);
  EXPECT_EQ(parse_annotation_purpose("held_out"), AnnotationPurpose::kEvaluation);
  EXPECT_EQ(parse_annotation_purpose("test"), AnnotationPurpose::kEvaluation);
  EXPECT_EQ(parse_annotation_purpose("train"), AnnotationPurpose::kTraining);
  EXPECT_EQ(parse_annotation_purpose("affordance"), AnnotationPurpose::kAffordance);
  EXPECT_FALSE(parse_annotation_purpose("later"));
  for (auto p : {AnnotationPurpose::kAffordance, AnnotationPurpose::kTraining,
                 AnnotationPurpose::kEvaluation}) {
    EXPECT_EQ(parse_annotation_purpose(to_string(p)), p);
  }
  EXPECT_EQ(trainable_purposes({}), (std::vector<AnnotationPurpose>{AnnotationPurpose::kAffordance,
                                                                    AnnotationPurpose::kTraining}));
  EXPECT_EQ(trainable_purposes({AnnotationPurpose::kEvaluation, AnnotationPurpose::kTraining}),
            std::vector<AnnotationPurpose>{AnnotationPurpose::kTraining});
  EXPECT_GRASP_ERROR(trainable_purposes({AnnotationPurpose::kEvaluation}), ErrorCode::kInvalidInput,
                     "never trained on");
}

// A database written before purposes existed: its labels all counted, so they are affordance
// labels, and their counts stay as they were.
TEST(AnnotationFile, LabelsFromBeforePurposesAreAffordanceLabels) {
  test::TempDir dir;
  const std::string path = dir.file("v2.db");
  {
    sqlite::Database db(path);
    for (int i = 0; i < 2; ++i) db.execute(schema_migrations()[static_cast<std::size_t>(i)]);
    db.set_user_version(2);
    db.execute(
        "INSERT INTO objects (id, key, name, revision) VALUES (1, 'widget', 'widget', 1);"
        "INSERT INTO counts (object_id, grasp, count) VALUES (1, 'tripod', 2);"
        "INSERT INTO annotations (object_id, object, grasp, subject, source, image_sha256, "
        "created_at, feature_model, features, classifier, image) VALUES (1, 'widget', 'tripod', "
        "'alice', 'lab', 'ab', '2026-01-01T00:00:00Z', 'm', NULL, 'tripod=1;', NULL);");
  }
  auto connection = std::make_shared<StoreConnection>(path);
  SqlAnnotationRepository annotations(connection);
  ASSERT_EQ(annotations.count({}), 1u);
  const Annotation old = annotations.list({})[0];
  EXPECT_EQ(old.purpose, AnnotationPurpose::kAffordance);
  EXPECT_TRUE(old.mirrored_features.empty());  // schema 9 added the column, NULL in old rows
  EXPECT_TRUE(annotations.remove(old.id));     // counted (schema 10 says so): its count goes out
  EXPECT_EQ(SqlAffordanceRepository(connection).find("widget")->counts,
            (GraspDistribution{{"tripod", 1}}));
  EXPECT_EQ(connection->integrity_check(), "ok");
}

// A database at schema 10 counted a task's labels wherever their object counted them: schema 11
// keeps that, so a label deleted after the upgrade takes its count out of its task.
TEST(AnnotationFile, LabelsOfATaskFromBeforeSchema11StayCountedInIt) {
  test::TempDir dir;
  const std::string path = dir.file("v10.db");
  {
    sqlite::Database db(path);
    db.define_function("name_key", &name_key);  // migration 3 calls it, as StoreConnection has it
    for (int i = 0; i < 10; ++i) db.execute(schema_migrations()[static_cast<std::size_t>(i)]);
    db.set_user_version(10);
    db.execute(
        "INSERT INTO objects (id, key, name, revision) VALUES (1, 'mug', 'mug', 1);"
        "INSERT INTO counts (object_id, grasp, count) VALUES (1, 'tripod', 2);"
        "INSERT INTO tasks (id, object_id, key, name, revision) VALUES (1, 1, 'drink', 'drink', 1);"
        "INSERT INTO task_counts (task_id, grasp, count) VALUES (1, 'tripod', 2);"
        "INSERT INTO annotations (id, object_id, object, grasp, subject, source, image_sha256, "
        "created_at, feature_model, features, classifier, image, purpose, task, counted) VALUES "
        "(1, 1, 'mug', 'tripod', 'alice', 'lab', 'ab', '2026-01-01T00:00:00Z', 'm', NULL, '{}', "
        "NULL, 'affordance', 'drink', 1), "
        "(2, 1, 'mug', 'tripod', 'bob', 'lab', 'cd', '2026-01-01T00:00:00Z', 'm', NULL, '{}', "
        "NULL, 'affordance', 'drink', 1);");
  }
  auto connection = std::make_shared<StoreConnection>(path);
  SqlAnnotationRepository annotations(connection);
  EXPECT_TRUE(annotations.remove(1));
  const auto mug = SqlAffordanceRepository(connection).find("mug");
  ASSERT_TRUE(mug);
  EXPECT_EQ(mug->counts, (GraspDistribution{{"tripod", 1}}));
  ASSERT_EQ(mug->tasks.size(), 1u);
  EXPECT_EQ(mug->tasks[0].counts, (GraspDistribution{{"tripod", 1}}));
  EXPECT_EQ(connection->integrity_check(), "ok");
}

// Databases before schema 6 stored p(g|i) as "grasp=p;" text. Migration 6 rewrites each row as
// a JSON object; a row it cannot read stays, and reading it names the row rather than failing in
// a number parser. (The file is written at schema 2, the first with annotations; opening it
// applies 3 to 6.)
TEST(AnnotationFile, OldClassifierTextBecomesJsonAndACorruptRowIsNamed) {
  test::TempDir dir;
  const std::string path = dir.file("v2.db");
  {
    sqlite::Database db(path);
    for (int i = 0; i < 2; ++i) db.execute(schema_migrations()[static_cast<std::size_t>(i)]);
    db.set_user_version(2);
    const auto row = [](int id, const std::string& classifier) {
      return "(" + std::to_string(id) +
             ", 'widget', 'tripod', 'alice', 'lab', 'ab', '2026-01-01T00:00:00Z', 'm', NULL, '" +
             classifier + "', NULL)";
    };
    db.execute(
        "INSERT INTO annotations (id, object, grasp, subject, source, image_sha256, created_at, "
        "feature_model, features, classifier, image) VALUES " +
        row(1, "medium_wrap=0.69999999999999996;power_sphere=1e-05;") + ", " + row(2, "") + ", " +
        row(3, "tripod=oops;"));
  }
  auto connection = std::make_shared<StoreConnection>(path);
  SqlAnnotationRepository annotations(connection);
  EXPECT_EQ(annotations.get(1)->classifier,
            (GraspDistribution{{"medium_wrap", 0.7}, {"power_sphere", 1e-05}}));
  EXPECT_EQ(annotations.get(2)->classifier, GraspDistribution{});
  EXPECT_GRASP_ERROR(annotations.get(3), ErrorCode::kInternal,
                     "annotation 3: the stored classifier column is corrupt");
  EXPECT_GRASP_ERROR(annotations.list({}), ErrorCode::kInternal, "annotation 3");

  sqlite::Database db(path);
  sqlite::Statement stored(db, "SELECT classifier FROM annotations WHERE id = 1");
  ASSERT_TRUE(stored.step());
  EXPECT_EQ(stored.column_text(0), "{\"medium_wrap\":0.69999999999999996,\"power_sphere\":1e-05}");
}

TEST_P(AnnotationStoreTest, AClassifierIsStoredAsJsonAndComesBackExactly) {
  Annotation a = label("widget", "tripod", "alice");
  a.classifier = {{"tripod", 0.1}, {"lateral", 1.0 / 3.0}};
  const Annotation stored = annotations_->add(a);
  EXPECT_EQ(annotations_->get(stored.id)->classifier, a.classifier);
  const std::string text = connection_->with([&](sql::Database& db) {
    sql::Statement s(db, "SELECT classifier FROM annotations WHERE id = ?1");
    s.bind(1, stored.id);
    s.step();
    return s.column_text(0);
  });
  EXPECT_EQ(nlohmann::json::parse(text), nlohmann::json(a.classifier)) << text;
}

using ModelStore = test::StoreTest;

TEST_P(ModelStore, LearnedHeadsKeepVersionsAndTheNewestIsServed) {
  SqlLearnedHeadRepository heads(connect());
  EXPECT_FALSE(heads.latest("base", 0));
  LearnedHead head;
  head.base_model = "base";
  head.labels = {"medium_wrap", "tripod"};
  head.prior = {0.25, 0.75};
  head.model.classes = 2;
  head.model.dimensions = 1;
  head.model.mean = {0.5};
  head.model.scale = {2.0};
  head.model.weights = {1.0, 0.0, -1.0, 0.5};
  head.examples = 12;
  head.held_out_accuracy = 0.75;
  EXPECT_EQ(heads.save(head), 1);
  head.model.weights = {2.0, 0.0, -2.0, 0.5};
  EXPECT_EQ(heads.save(head), 2);
  const auto latest = heads.latest("base", 0);
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->version, 2);
  EXPECT_EQ(latest->labels, head.labels);
  EXPECT_EQ(latest->prior, head.prior);
  EXPECT_EQ(latest->model.weights, head.model.weights);
  EXPECT_EQ(latest->model.dimensions, 1u);
  EXPECT_FALSE(heads.latest("other", 0));
  // A retired head is kept but not served, and its version is never given again.
  EXPECT_TRUE(heads.retire(2));
  EXPECT_FALSE(heads.retire(2));
  EXPECT_FALSE(heads.retire(9));
  EXPECT_EQ(heads.latest("base", 0)->version, 1);
  EXPECT_EQ(heads.save(head), 3);
  EXPECT_EQ(heads.latest("base", 0)->version, 3);
  EXPECT_TRUE(heads.retire(3));
  EXPECT_TRUE(heads.retire(1));
  EXPECT_FALSE(heads.latest("base", 0));
  // Asked for a layout, the newest head of it is found, newer ones of another passed over.
  EXPECT_EQ(heads.save(head), 4);
  head.model.dimensions = 2;
  head.model.mean = {0.5, 0.5};
  head.model.scale = {2.0, 2.0};
  head.model.weights = {1.0, 0.0, 0.0, -1.0, 0.5, 0.0};
  EXPECT_EQ(heads.save(head), 5);
  EXPECT_EQ(heads.latest("base", 0)->version, 5);
  EXPECT_EQ(heads.latest("base", 1)->version, 4);
  EXPECT_EQ(heads.latest("base", 2)->version, 5);
  EXPECT_FALSE(heads.latest("base", 3));
}

TEST_P(ModelStore, PriorsArePutFoundAndRemoved) {
  SqlPriorRepository priors(connect());
  EXPECT_FALSE(priors.find("m"));
  priors.put("m", {{"medium_wrap", 3.0}, {"tripod", 1.0}});
  EXPECT_EQ(*priors.find("m"), (GraspDistribution{{"medium_wrap", 3.0}, {"tripod", 1.0}}));
  priors.put("m", {{"tripod", 1.0}});
  EXPECT_EQ(*priors.find("m"), (GraspDistribution{{"tripod", 1.0}}));
  EXPECT_TRUE(priors.remove("m"));
  EXPECT_FALSE(priors.remove("m"));
}

TEST_P(ModelStore, LabelsAndHeadsSurviveReopening) {
  SqlAnnotationRepository(connect(true)).add(label("widget", "tripod", "alice"));
  auto connection = connect(true);
  EXPECT_EQ(SqlAnnotationRepository(connection).count({}), 1u);
  EXPECT_EQ(SqlAffordanceRepository(connection).find("widget")->counts.at("tripod"), 1.0);
  if (GetParam() == test::Backend::kSqlite) {
    EXPECT_EQ(connection->integrity_check(), "ok");
  }
}

// One training at a time across the servers of a PostgreSQL database; an SQLite file has one.
TEST_P(AnnotationStoreTest, AnAnnotationForATaskCountsTowardTheTaskAndItsObject) {
  Annotation a = label("mug", "medium_wrap", "alice");
  a.task = "drink";
  const Annotation stored = annotations_->add(a);
  EXPECT_EQ(annotations_->get(stored.id)->task, "drink");
  auto mug = objects_->find("mug");
  ASSERT_TRUE(mug);
  EXPECT_EQ(mug->counts, (GraspDistribution{{"medium_wrap", 1}}));
  ASSERT_EQ(mug->tasks.size(), 1u);
  EXPECT_EQ(mug->tasks[0].name, "drink");
  EXPECT_EQ(mug->tasks[0].counts, (GraspDistribution{{"medium_wrap", 1}}));
  annotations_->add(label("mug", "medium_wrap", "bob"));  // keeps the mug, not the task
  ASSERT_TRUE(annotations_->remove(stored.id));
  mug = objects_->find("mug");
  ASSERT_TRUE(mug);
  EXPECT_EQ(mug->counts, (GraspDistribution{{"medium_wrap", 1}}));
  EXPECT_TRUE(mug->tasks.empty()) << "its count went back out of the task, which had no other";
}

Annotation for_task(Annotation a, const std::string& task) {
  a.task = task;
  return a;
}

const TaskAffordance* task_of(const ObjectAffordance& object, const std::string& name) {
  for (const TaskAffordance& task : object.tasks) {
    if (task.name == name) return &task;
  }
  return nullptr;
}

TaskChange task_counts_of(const std::string& object, const std::string& task,
                          GraspDistribution counts) {
  TaskChange change;
  change.object = object;
  change.task = task;
  change.counts = std::move(counts);
  return change;
}

// A task's counts and its object's are replaced apart: a label deleted takes its count out of
// each that still holds it, and only of those.
TEST_P(AnnotationStoreTest, DeletingALabelTakesOutOnlyTheTaskCountsThatHoldIt) {
  const Annotation alice = annotations_->add(for_task(label("mug", "tripod", "alice"), "drink"));
  annotations_->add(for_task(label("mug", "tripod", "bob"), "drink"));
  objects_->apply_task(task_counts_of("mug", "drink", {{"tripod", 7.0}}));
  ASSERT_TRUE(annotations_->remove(alice.id));
  auto mug = objects_->find("mug");
  ASSERT_TRUE(mug && task_of(*mug, "drink"));
  EXPECT_EQ(task_of(*mug, "drink")->counts, (GraspDistribution{{"tripod", 7.0}}))
      << "the task's counts set by hand lost a label's count";
  EXPECT_EQ(mug->counts, (GraspDistribution{{"tripod", 1.0}})) << "the object's still held it";

  // The other way round: the object's counts replaced, the task's still the labels'.
  const Annotation carol = annotations_->add(for_task(label("mug", "lateral", "carol"), "pour"));
  objects_->apply(counts_of("mug", {{"tripod", 5.0}}));
  ASSERT_TRUE(annotations_->remove(carol.id));
  mug = objects_->find("mug");
  ASSERT_TRUE(mug);
  EXPECT_EQ(mug->counts, (GraspDistribution{{"tripod", 5.0}}));
  EXPECT_FALSE(task_of(*mug, "pour")) << "the task's only count stayed in it";

  // A task deleted and made again by hand holds none of the old task's labels.
  const Annotation dave = annotations_->add(for_task(label("mug", "hook", "dave"), "hang"));
  objects_->remove_task("mug", "hang", {});
  objects_->apply_task(task_counts_of("mug", "hang", {{"hook", 3.0}}));
  ASSERT_TRUE(annotations_->remove(dave.id));
  mug = objects_->find("mug");
  ASSERT_TRUE(mug && task_of(*mug, "hang"));
  EXPECT_EQ(task_of(*mug, "hang")->counts, (GraspDistribution{{"hook", 3.0}}));
}

// A rebuild counts the matching labels in their tasks again, so deleting one takes its count out.
TEST_P(AnnotationStoreTest, ARebuiltTaskLosesTheCountOfALabelDeleted) {
  const Annotation alice = annotations_->add(for_task(label("mug", "tripod", "alice"), "drink"));
  annotations_->add(for_task(label("mug", "tripod", "bob"), "drink"));
  objects_->apply_task(task_counts_of("mug", "drink", {{"tripod", 7.0}}));
  annotations_->rebuild_counts("mug", {}, {});
  ASSERT_TRUE(annotations_->remove(alice.id));
  const auto mug = objects_->find("mug");
  ASSERT_TRUE(mug && task_of(*mug, "drink"));
  EXPECT_EQ(task_of(*mug, "drink")->counts, (GraspDistribution{{"tripod", 1.0}}));
  EXPECT_EQ(mug->counts, (GraspDistribution{{"tripod", 1.0}}));
}

// A rebuild that left the tasks alone would keep what the excluded subject taught each task.
TEST_P(AnnotationStoreTest, ARebuildRecountsEachTaskFromTheLabelsThatCarryIt) {
  annotations_->add(for_task(label("mug", "medium_wrap", "alice"), "drink"));
  annotations_->add(for_task(label("mug", "tripod", "bob"), "drink"));
  annotations_->add(for_task(label("mug", "tripod", "bob"), "Drink"));
  annotations_->add(for_task(label("mug", "hook", "alice"), "pour"));
  annotations_->add(label("mug", "lateral", "bob"));
  annotations_->add(for_task(
      with_purpose(label("mug", "power_sphere", "bob"), AnnotationPurpose::kEvaluation), "hang"));
  TaskChange drink;
  drink.object = "mug";
  drink.task = "drink";
  drink.distribution = GraspDistribution{{"power_sphere", 1.0}};
  objects_->apply_task(drink);
  TaskChange display;
  display.object = "mug";
  display.task = "display";
  display.counts = GraspDistribution{{"tripod", 2.0}};
  display.distribution = GraspDistribution{{"lateral", 1.0}};
  objects_->apply_task(display);
  annotations_->add(for_task(label("mug", "medium_wrap", "carol"), "wash"));
  const std::int64_t revision = objects_->revision();

  AnnotationFilter others;
  others.exclude_subjects = {"alice", "carol"};
  const ObjectAffordance rebuilt = annotations_->rebuild_counts("mug", others, {});
  EXPECT_EQ(objects_->revision(), revision + 1) << "one transaction, one revision";
  EXPECT_EQ(rebuilt.counts, (GraspDistribution{{"tripod", 2.0}, {"lateral", 1.0}}));
  ASSERT_TRUE(task_of(rebuilt, "drink"));
  EXPECT_EQ(task_of(rebuilt, "drink")->counts, (GraspDistribution{{"tripod", 2.0}}))
      << "both spellings count toward the one task";
  EXPECT_FALSE(task_of(rebuilt, "drink")->distribution) << "the labels are its affordance now";
  EXPECT_EQ(task_of(rebuilt, "drink")->revision, rebuilt.revision);
  EXPECT_FALSE(task_of(rebuilt, "pour")) << "only the excluded subject taught it";
  EXPECT_FALSE(task_of(rebuilt, "wash"));
  EXPECT_FALSE(task_of(rebuilt, "hang")) << "a held-out label is no observation";
  ASSERT_TRUE(task_of(rebuilt, "display"));
  EXPECT_TRUE(task_of(rebuilt, "display")->counts.empty());
  EXPECT_EQ(task_of(rebuilt, "display")->distribution, (GraspDistribution{{"lateral", 1.0}}))
      << "a distribution set by hand is not the labels' to replace";
  const auto stored = objects_->find("mug");
  ASSERT_TRUE(stored);
  ASSERT_EQ(stored->tasks.size(), rebuilt.tasks.size());
  EXPECT_EQ(stored->revision, rebuilt.revision);

  // Rebuilt from every label again, a task the object lost comes back, counted.
  const ObjectAffordance all = annotations_->rebuild_counts("mug", {}, {});
  ASSERT_TRUE(task_of(all, "pour"));
  EXPECT_EQ(task_of(all, "pour")->counts, (GraspDistribution{{"hook", 1.0}}));
  EXPECT_EQ(task_of(all, "drink")->counts,
            (GraspDistribution{{"medium_wrap", 1.0}, {"tripod", 2.0}}));
}

TEST_P(ModelStore, OneTrainingAtATimeAcrossServers) {
  SqlTrainingLock here(connect());
  SqlTrainingLock there(connect());
  ASSERT_TRUE(here.try_acquire());
  const bool shared = GetParam() == test::Backend::kPostgres;
  EXPECT_EQ(there.try_acquire(), !shared);
  if (!shared) there.release();
  here.release();
  EXPECT_TRUE(there.try_acquire());
  there.release();
  {
    auto connection = connect();
    SqlTrainingLock gone(connection);
    ASSERT_TRUE(gone.try_acquire());
  }  // its connection closed, as a replica that dies closes it: the lock goes with it
  // The server lets go as the closed session's process ends, a moment after the close.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  bool acquired = here.try_acquire();
  while (!acquired && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    acquired = here.try_acquire();
  }
  EXPECT_TRUE(acquired);
  here.release();
}

INSTANTIATE_TEST_SUITE_P(Backends, AnnotationStoreTest,
                         ::testing::Values(test::Backend::kSqlite, test::Backend::kPostgres),
                         test::backend_name);
INSTANTIATE_TEST_SUITE_P(Backends, ModelStore,
                         ::testing::Values(test::Backend::kSqlite, test::Backend::kPostgres),
                         test::backend_name);

}  // namespace
}  // namespace grasp
