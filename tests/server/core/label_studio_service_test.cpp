// LabelStudioService with a fake classifier and a fake image fetcher, on SQLite :memory:.
#include "label_studio_service.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>

#include "error.h"
#include "expect_error.h"
#include "fake_classifier.h"
#include "sql_affordance_repository.h"
#include "sql_annotation_repository.h"
#include "sql_model_repositories.h"
#include "store_connection.h"

namespace grasp {
namespace {

// Serves the bytes it was given per URL; anything else could not be fetched.
class FakeFetcher : public ImageFetcher {
 public:
  std::string fetch(const std::string& url, std::optional<std::int64_t>, std::string*) override {
    ++fetches;
    auto it = images.find(url);
    if (it == images.end())
      throw Error(ErrorCode::kUnavailable, "could not fetch the task's image");
    return it->second;
  }
  std::map<std::string, std::string> images;
  int fetches = 0;
};

class LabelStudioServiceTest : public ::testing::Test {
 protected:
  LabelStudioServiceTest() {
    serving_.serve(
        serving_model(std::make_shared<test::FakeClassifier>(
                          std::vector<std::string>{"medium_wrap", "power_sphere", "lateral_tripod"},
                          Probabilities{0.6, 0.3, 0.1}),
                      ""));
    fetcher_.images = {
        {"a.png", "image a"}, {"b.png", "image b"}, {"bad.png", "bad"}, {"busy.png", "busy"}};
  }

  LabelStudioAnnotation annotation(std::int64_t id, std::optional<std::string> choice,
                                   const std::string& url = "a.png") {
    LabelStudioAnnotation a;
    a.id = id;
    a.choice = std::move(choice);
    a.subject = "label-studio-user-7";
    a.task = {3, url, "widget"};
    return a;
  }

  std::vector<Annotation> stored(std::int64_t id) {
    AnnotationFilter filter;
    filter.sources = {"label-studio:" + std::to_string(id)};
    return annotation_store_.list(filter);
  }

  SyncOutcome upsert(const LabelStudioAnnotation& a) {
    LabelStudioEvent event;
    event.kind = LabelStudioEvent::Kind::kUpsert;
    event.annotations = {a};
    return service_.handle(event).synced.at(0);
  }

  std::shared_ptr<StoreConnection> connection_ =
      std::make_shared<StoreConnection>(":memory:", StoreConnection::Options{false});
  SqlAffordanceRepository objects_{connection_};
  SqlAnnotationRepository annotation_store_{connection_};
  SqlLearnedHeadRepository heads_{connection_};
  AffordanceService affordances_{objects_};
  ServingModelSlot serving_;
  ObjectLookup lookup_{objects_};
  RecognitionService recognition_{serving_, lookup_};
  AnnotationService annotations_{recognition_, annotation_store_};
  TrainingService training_{serving_, annotation_store_, heads_};
  FakeFetcher fetcher_;
  LabelStudioService service_{serving_,     recognition_, lookup_,  affordances_,
                              annotations_, training_,    fetcher_, false};
};

TEST(LabelStudioChoicesTest, ConfigValuesMapForgivinglyAndTheUnknownAreKept) {
  const ChoiceMap map =
      map_choices({"Power Sphere", "karate chop", "POWER_SPHERE", "MediumWrap", ""});
  EXPECT_EQ(map.offered, (std::vector<std::pair<std::string, std::string>>{
                             {"power_sphere", "Power Sphere"}, {"medium_wrap", "MediumWrap"}}));
  EXPECT_EQ(map.unknown, (std::vector<std::string>{"karate chop", ""}));
}

TEST_F(LabelStudioServiceTest, APredictionIsTheBestTypeTheConfigOffersInItsOwnWords) {
  LabelConfig config;
  config.choices = {"Lateral Tripod", "Power Sphere", "Karate Chop"};
  const PredictionBatch batch = service_.predict(config, {{1, "a.png", "widget"}});
  ASSERT_EQ(batch.tasks.size(), 1u);
  ASSERT_TRUE(batch.tasks[0].choice);
  EXPECT_EQ(*batch.tasks[0].choice, "Power Sphere");  // medium_wrap is best, but not offered
  EXPECT_GT(batch.tasks[0].score, 0.0);
  EXPECT_EQ(batch.model_version, service_.model_version());

  // Without choices, our own ids; with only unknown ones, nothing to choose.
  EXPECT_EQ(*service_.predict(LabelConfig{}, {{1, "a.png", ""}}).tasks[0].choice, "medium_wrap");
  LabelConfig unknown;
  unknown.choices = {"Karate Chop"};
  EXPECT_FALSE(service_.predict(unknown, {{1, "a.png", ""}}).tasks[0].choice);
  EXPECT_EQ(service_.setup(unknown).unknown_choices, std::vector<std::string>{"Karate Chop"});
}

TEST_F(LabelStudioServiceTest, ATaskThatCannotBeFetchedOrReadCostsOnlyItsOwnPrediction) {
  const PredictionBatch batch = service_.predict(
      LabelConfig{},
      {{1, "a.png", ""}, {2, "gone.png", ""}, {3, "bad.png", ""}, {4, "", ""}, {5, "b.png", ""}});
  ASSERT_EQ(batch.tasks.size(), 5u);
  EXPECT_TRUE(batch.tasks[0].choice);
  for (int i : {1, 2, 3}) {
    SCOPED_TRACE(i);
    EXPECT_FALSE(batch.tasks[i].choice);
    EXPECT_EQ(batch.tasks[i].score, 0.0);
  }
  EXPECT_TRUE(batch.tasks[4].choice);
  // No model: the whole batch waits, as every recognition does.
  const ServingModelSlot loading;
  RecognitionService recognition{loading, lookup_};
  LabelStudioService service{loading,      recognition, lookup_,  affordances_,
                             annotations_, training_,   fetcher_, false};
  EXPECT_THROW(service.predict(LabelConfig{}, {{1, "a.png", ""}}), Error);
}

// What one request may cost is bounded: at most kMaxPredictTasks tasks, and none once its client
// has gone; a full queue is the server's answer to the whole request, not each task's.
TEST_F(LabelStudioServiceTest, APredictRequestIsBoundedStopsForNoOneAndIsRefusedWhenBusy) {
  const std::vector<LabelStudioTask> most(kMaxPredictTasks, LabelStudioTask{1, "a.png", ""});
  EXPECT_EQ(service_.predict(LabelConfig{}, most).tasks.size(), kMaxPredictTasks);
  std::vector<LabelStudioTask> over = most;
  over.push_back({2, "a.png", ""});
  const int fetched = fetcher_.fetches;
  EXPECT_GRASP_ERROR(service_.predict(LabelConfig{}, over), ErrorCode::kTooLarge, "at most 100");
  EXPECT_EQ(fetcher_.fetches, fetched) << "refused before any task is worked on";

  int asked = 0;
  const auto gone_after_two = [&asked] { return ++asked > 2; };
  EXPECT_GRASP_ERROR(service_.predict(LabelConfig{}, most, gone_after_two), ErrorCode::kUnavailable,
                     "the client went away");
  EXPECT_EQ(fetcher_.fetches, fetched + 2);

  EXPECT_GRASP_ERROR(
      service_.predict(LabelConfig{}, {{1, "a.png", ""}, {2, "busy.png", ""}, {3, "a.png", ""}}),
      ErrorCode::kUnavailable, "busy");
}

TEST_F(LabelStudioServiceTest, AnnotationsFollowLabelStudiosAndFailuresChangeNothing) {
  EXPECT_EQ(upsert(annotation(41, "Medium Wrap")).status, SyncStatus::kCreated);
  EXPECT_EQ(upsert(annotation(41, "medium_wrap")).status, SyncStatus::kUnchanged);
  EXPECT_EQ(fetcher_.fetches, 1);
  ASSERT_EQ(stored(41).size(), 1u);
  const std::int64_t first = stored(41)[0].id;

  // The image cannot be fetched, or does not decode: what was there stays.
  EXPECT_THROW(upsert(annotation(41, "Power Sphere", "gone.png")), Error);
  EXPECT_THROW(upsert(annotation(41, "Power Sphere", "bad.png")), Error);
  ASSERT_EQ(stored(41).size(), 1u);
  EXPECT_EQ(stored(41)[0].id, first);
  EXPECT_EQ(objects_.find("widget")->counts, (GraspDistribution{{"medium_wrap", 1.0}}));

  EXPECT_EQ(upsert(annotation(41, "Power Sphere")).status, SyncStatus::kUpdated);
  EXPECT_EQ(objects_.find("widget")->counts, (GraspDistribution{{"power_sphere", 1.0}}));
  EXPECT_EQ(upsert(annotation(41, std::nullopt)).status,
            SyncStatus::kDeleted);  // cancelled or emptied
  EXPECT_TRUE(stored(41).empty());
  EXPECT_EQ(upsert(annotation(41, std::nullopt)).status, SyncStatus::kUnchanged);

  EXPECT_THROW(upsert(annotation(42, "karate chop")), Error);
  EXPECT_TRUE(stored(42).empty());
}

// An event with several annotations is read whole before any is written: one that fails (an
// unknown type, an image refused or unreadable) leaves every one of them as it was.
TEST_F(LabelStudioServiceTest, AnEventWithAFailingAnnotationWritesNoneOfIt) {
  EXPECT_EQ(upsert(annotation(50, "Medium Wrap")).status, SyncStatus::kCreated);
  const auto counts = objects_.find("widget")->counts;
  const std::int64_t revision = objects_.revision();
  LabelStudioEvent event;
  event.kind = LabelStudioEvent::Kind::kUpsert;
  for (const auto& last :
       {annotation(52, "karate chop"), annotation(52, "Power Sphere", "gone.png"),
        annotation(52, "Power Sphere", "bad.png")}) {
    event.annotations = {annotation(51, "Medium Wrap", "b.png"), annotation(50, std::nullopt),
                         last};
    EXPECT_THROW(service_.handle(event), Error);
    EXPECT_TRUE(stored(51).empty());
    EXPECT_EQ(stored(50).size(), 1u);
    EXPECT_TRUE(stored(52).empty());
    EXPECT_EQ(objects_.find("widget")->counts, counts);
    EXPECT_EQ(objects_.revision(), revision);
  }
  event.annotations = {annotation(51, "Medium Wrap", "b.png"), annotation(50, std::nullopt),
                       annotation(52, "Power Sphere")};
  const EventOutcome done = service_.handle(event);
  ASSERT_EQ(done.synced.size(), 3u);
  EXPECT_EQ(done.synced[0].status, SyncStatus::kCreated);
  EXPECT_EQ(done.synced[1].status, SyncStatus::kDeleted);
  EXPECT_EQ(done.synced[2].status, SyncStatus::kCreated);
  EXPECT_EQ(done.synced[2].annotation, stored(52).at(0).id);
  EXPECT_TRUE(stored(50).empty());
}

// An event naming one annotation twice is refused whole: writing both would store the second and
// answer an id for the first that is not stored. One whose client has gone stops, writing none.
TEST_F(LabelStudioServiceTest, AnEventNamingAnAnnotationTwiceOrForNoOneWritesNothing) {
  EXPECT_EQ(upsert(annotation(60, "Tripod")).status, SyncStatus::kCreated);
  const std::int64_t revision = objects_.revision();
  LabelStudioEvent event;
  event.kind = LabelStudioEvent::Kind::kUpsert;
  event.annotations = {annotation(61, "Medium Wrap"), annotation(61, "Lateral")};
  EXPECT_GRASP_ERROR(service_.handle(event), ErrorCode::kInvalidInput, "names annotation 61 twice");
  event.annotations = {annotation(60, "Medium Wrap"), annotation(60, std::nullopt)};
  EXPECT_GRASP_ERROR(service_.handle(event), ErrorCode::kInvalidInput, "names annotation 60 twice");
  EXPECT_TRUE(stored(61).empty());
  ASSERT_EQ(stored(60).size(), 1u);
  EXPECT_EQ(stored(60)[0].grasp, "tripod");

  event.annotations = {annotation(62, "Medium Wrap"), annotation(63, "Lateral", "b.png")};
  for (int stop_at : {1, 3}) {  // while images are fetched, and while they are recognized
    SCOPED_TRACE(stop_at);
    int asked = 0;
    EXPECT_GRASP_ERROR(service_.handle(event, [&] { return ++asked >= stop_at; }),
                       ErrorCode::kUnavailable, "the client went away");
    EXPECT_TRUE(stored(62).empty());
    EXPECT_TRUE(stored(63).empty());
  }
  EXPECT_EQ(objects_.revision(), revision);
}

TEST_F(LabelStudioServiceTest, RemoveAndTrainEvents) {
  upsert(annotation(41, "Medium Wrap"));
  upsert(annotation(42, "Power Sphere", "b.png"));
  LabelStudioEvent remove;
  remove.kind = LabelStudioEvent::Kind::kRemove;
  remove.removed = {41, 42, 43};
  EXPECT_EQ(service_.handle(remove).removed, 2u);
  EXPECT_EQ(service_.handle(remove).removed, 0u);

  LabelStudioEvent train;
  train.kind = LabelStudioEvent::Kind::kTrain;
  const EventOutcome started = service_.handle(train);
  ASSERT_TRUE(started.training);
  EXPECT_EQ(started.training->state, TrainingStatus::State::kRunning);
  training_.wait();
  EXPECT_NE(training_.status().state, TrainingStatus::State::kIdle);

  LabelStudioEvent other;
  EXPECT_TRUE(service_.handle(other).synced.empty());
}

}  // namespace
}  // namespace grasp
