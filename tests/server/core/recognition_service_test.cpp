#include "recognition_service.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "error.h"
#include "expect_error.h"
#include "fake_classifier.h"
#include "fake_lexicon.h"
#include "memory_repository.h"

namespace grasp {
namespace {

using test::FakeClassifier;

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere", "lateral_tripod",
                                          "prismatic_2_finger"};
const Probabilities kClassifier = {0.4, 0.3, 0.2, 0.1};

void expect_near_all(const Probabilities& actual, const Probabilities& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(actual[i], expected[i], 1e-12) << "entry " << i;
  }
}

bool has_note_containing(const Recognition& r, const std::string& text) {
  return std::any_of(r.notes.begin(), r.notes.end(),
                     [&](const std::string& note) { return note.find(text) != std::string::npos; });
}

class RecognitionServiceTest : public ::testing::Test {
 protected:
  RecognitionServiceTest() {
    ObjectAffordance mug;
    mug.name = "mug";
    mug.aliases = {"coffee cup"};
    // tripod is not one of the model's labels: over the labels it is dropped.
    mug.counts = {{"medium_wrap", 3}, {"prismatic_2_finger", 1}, {"tripod", 4}};
    repository_.add(mug);
    ObjectAffordance key;
    key.name = "key";
    key.counts = {{"lateral", 5}};  // nothing on the model's labels
    repository_.add(key);
    ObjectAffordance ball;
    ball.name = "ball";
    ball.counts = {{"power_sphere", 1}};
    repository_.add(ball);
    serve(model_);
  }

  void serve(std::shared_ptr<const GraspClassifier> model) {
    serving_.serve(serving_model(std::move(model), "fingerprint"));
  }

  Recognition recognize(const std::string& object, double smoothing = 0.0,
                        AffordanceKind kind = AffordanceKind::kVaried) const {
    RecognitionRequest request;
    request.image = "image bytes";
    request.object = object;
    request.smoothing = smoothing;
    request.affordance_kind = kind;
    return service_.recognize(request);
  }

  test::MemoryRepository repository_;
  ServingModelSlot serving_;
  ObjectLookup objects_{repository_};
  RecognitionService service_{serving_, objects_};
  std::shared_ptr<FakeClassifier> model_ = std::make_shared<FakeClassifier>(kLabels, kClassifier);
};

TEST_F(RecognitionServiceTest, KnownObjectFusesTheVariedAffordance) {
  const Recognition r = recognize("mug");
  EXPECT_TRUE(r.object.known);
  EXPECT_EQ(r.object.name, "mug");
  EXPECT_TRUE(r.affordance_used);
  EXPECT_FALSE(r.affordance_conflict);
  expect_near_all(r.classifier, kClassifier);
  expect_near_all(r.prior, {0.25, 0.25, 0.25, 0.25});
  expect_near_all(r.affordance, {0.75, 0.0, 0.0, 0.25});
  // 0.4·0.75 = 0.3 and 0.1·0.25 = 0.025, over 0.325.
  expect_near_all(r.fused, {0.3 / 0.325, 0.0, 0.0, 0.025 / 0.325});
  EXPECT_EQ(r.best, 0u);
  EXPECT_EQ(r.model->classifier, model_);
  EXPECT_EQ(r.model, serving_.current());
}

TEST_F(RecognitionServiceTest, UniformAffordanceWeighsEveryObservedTypeEqually) {
  const Recognition r = recognize("mug", 0.0, AffordanceKind::kUniform);
  // medium_wrap, prismatic_2_finger and tripod at 1/3 each; over the labels 1/2 and 1/2.
  expect_near_all(r.affordance, {0.5, 0.0, 0.0, 0.5});
  expect_near_all(r.fused, {0.8, 0.0, 0.0, 0.2});
}

TEST_F(RecognitionServiceTest, AnAliasResolvesToItsObject) {
  const Recognition r = recognize("Coffee-Cup");
  EXPECT_TRUE(r.object.known);
  EXPECT_EQ(r.object.query, "Coffee-Cup");
  EXPECT_EQ(r.object.name, "mug");
}

TEST_F(RecognitionServiceTest, UnknownObjectGivesTheClassifierAndSaysSo) {
  const Recognition r = recognize("teapot");
  EXPECT_FALSE(r.object.known);
  EXPECT_FALSE(r.object.name);
  EXPECT_EQ(r.object.query, "teapot");
  EXPECT_FALSE(r.affordance_used);
  expect_near_all(r.affordance, r.prior);
  expect_near_all(r.fused, kClassifier);
  EXPECT_TRUE(has_note_containing(r, "unknown object 'teapot'"));
}

// With 10k objects every unknown name cost 507 ms: the resolver was handed a list of every object
// and indexed it per call. Each WordNet lemma is now one indexed lookup, and nothing lists.
TEST_F(RecognitionServiceTest, AnUnknownNameIsLookedUpWordByWordWithoutListingEveryObject) {
  auto lexicon = std::make_shared<test::FakeLexicon>();
  lexicon->add({"coffee cup", "cup"}, {}).add({"teacup"}, {"coffee cup"});
  const ObjectLookup objects(repository_, lexicon);
  const RecognitionService service(serving_, objects);
  const auto recognize = [&](const std::string& object) {
    RecognitionRequest request;
    request.image = "image bytes";
    request.object = object;
    return service.recognize(request);
  };

  const Recognition teacup = recognize("teacup");
  EXPECT_EQ(teacup.object.name, "mug");
  EXPECT_EQ(teacup.object.method, ObjectMatch::kWordNetHypernym);
  EXPECT_EQ(teacup.object.path, (std::vector<std::string>{"teacup", "coffee cup"}));
  EXPECT_TRUE(teacup.affordance_used);
  EXPECT_EQ(recognize("blorft").object.method, ObjectMatch::kNone);
  EXPECT_EQ(recognize("mug").object.method, ObjectMatch::kName);
  EXPECT_EQ(repository_.list_calls(), 0) << "a resolution read every object";
  EXPECT_GT(repository_.find_name_calls(), 0) << "the lexicon's words were looked up";
}

TEST_F(RecognitionServiceTest, NoObjectGivesTheClassifierAndSaysSo) {
  const Recognition r = recognize("");
  EXPECT_FALSE(r.object.known);
  EXPECT_FALSE(r.affordance_used);
  expect_near_all(r.fused, kClassifier);
  EXPECT_TRUE(has_note_containing(r, "no object given"));
}

TEST_F(RecognitionServiceTest, UnknownObjectUnderANonUniformPriorStillGivesTheClassifier) {
  serve(std::make_shared<FakeClassifier>(kLabels, kClassifier, Probabilities{0.1, 0.2, 0.3, 0.4}));
  const Recognition r = recognize("teapot");
  expect_near_all(r.affordance, {0.1, 0.2, 0.3, 0.4});
  expect_near_all(r.fused, kClassifier);
}

TEST_F(RecognitionServiceTest, EveryOtherHandIsFusedWithTheSameAffordance) {
  model_->set_other_hands({{0.1, 0.1, 0.1, 0.7}});
  const Recognition r = recognize("mug");
  ASSERT_EQ(r.other_hands.size(), 1u);
  const OtherHandRecognition& other = r.other_hands[0];
  expect_near_all(other.classifier, {0.1, 0.1, 0.1, 0.7});
  // 0.1·0.75 = 0.075 and 0.7·0.25 = 0.175, over 0.25; the answer's own hand is unchanged.
  expect_near_all(other.fused, {0.3, 0.0, 0.0, 0.7});
  EXPECT_EQ(other.best, 3u);
  EXPECT_EQ(r.best, 0u);
}

TEST_F(RecognitionServiceTest, AffordanceOutsideTheModelsLabelsIsTakenAsThePrior) {
  const Recognition r = recognize("key");
  EXPECT_TRUE(r.object.known);
  EXPECT_FALSE(r.affordance_used);
  EXPECT_FALSE(r.affordance_conflict);
  expect_near_all(r.affordance, r.prior);
  expect_near_all(r.fused, kClassifier);
  EXPECT_TRUE(has_note_containing(r, "no weight on this model's labels"));
}

TEST_F(RecognitionServiceTest, SmoothingMixesUniformIntoTheAffordance) {
  const Recognition r = recognize("mug", 0.2);
  // 0.8·(0.75, 0, 0, 0.25) + 0.2·0.25 = (0.65, 0.05, 0.05, 0.25).
  expect_near_all(r.affordance, {0.65, 0.05, 0.05, 0.25});
  const double z = 0.4 * 0.65 + 0.3 * 0.05 + 0.2 * 0.05 + 0.1 * 0.25;
  expect_near_all(r.fused, {0.26 / z, 0.015 / z, 0.01 / z, 0.025 / z});
}

TEST_F(RecognitionServiceTest, SmoothingOutsideZeroToOneIsRefused) {
  for (double smoothing : {-0.1, 1.5, std::nan("")}) {
    try {
      recognize("mug", smoothing);
      ADD_FAILURE() << "accepted smoothing " << smoothing;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    }
  }
  EXPECT_EQ(model_->calls(), 0);  // refused before the classifier ran
}

TEST_F(RecognitionServiceTest, AnObjectOverTheNameLimitIsRefusedBeforeTheNetworkRuns) {
  const std::string over(101, 'm');
  try {
    recognize(over);
    FAIL() << "an over-long object was recognized";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(std::string(e.what()), "object is longer than 100 bytes (101)");
  }
  EXPECT_EQ(model_->calls(), 0);
  try {
    objects_.resolve(over);
    FAIL() << "an over-long object was resolved";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
  }
  EXPECT_TRUE(recognize(std::string(100, 'm')).notes.size() > 0) << "at the limit";
}

TEST_F(RecognitionServiceTest, ZeroWhereverTheClassifierIsNotIsDefinedAndFlagged) {
  serve(std::make_shared<FakeClassifier>(kLabels, Probabilities{0.7, 0.0, 0.3, 0.0}));
  const Recognition r = recognize("ball");  // only power_sphere, which the classifier rules out
  EXPECT_TRUE(r.affordance_conflict);
  for (double p : r.fused) EXPECT_TRUE(std::isfinite(p));
  expect_near_all(r.fused, {0.7, 0.0, 0.3, 0.0});
  EXPECT_EQ(r.best, 0u);
  EXPECT_TRUE(has_note_containing(r, "zero to every grasp the affordance allows"));
}

TEST_F(RecognitionServiceTest, NoModelIsUnavailable) {
  const ServingModelSlot loading;
  RecognitionService empty(loading, objects_);
  EXPECT_EQ(loading.current(), nullptr);
  RecognitionRequest request;
  request.image = "x";
  try {
    empty.recognize(request);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
  }
}

TEST_F(RecognitionServiceTest, PassesTheRoiAndPropagatesClassifierErrors) {
  RecognitionRequest request;
  request.image = "image";
  request.roi = Roi{1, 2, 30, 40};
  service_.recognize(request);
  ASSERT_TRUE(model_->last_roi());
  EXPECT_EQ(model_->last_roi()->width, 30);
  request.image = "bad";
  try {
    service_.recognize(request);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
  }
}

TEST_F(RecognitionServiceTest, ThePixelLimitBoundsAWholeRequestReadFromTheHeaders) {
  auto model = std::make_shared<FakeClassifier>(kLabels, kClassifier);
  model->set_max_pixels(40'000'000);
  serve(model);
  const auto requests = [](std::size_t n, const char* size) {
    std::vector<RecognitionRequest> out(n);
    for (auto& request : out) request.image = size;
    return out;
  };
  EXPECT_GRASP_ERROR(service_.recognize_all(requests(16, "6300x6300")), ErrorCode::kTooLarge,
                     "the 16 images declare 635040000 pixels in all, over the limit of 40000000");
  EXPECT_EQ(model->calls(), 0);  // nothing was decoded
  EXPECT_GRASP_ERROR(service_.recognize_all(requests(1, "6400x6400")), ErrorCode::kTooLarge,
                     "the image declares 6400x6400 pixels, over the limit of 40000000");
  EXPECT_EQ(model->calls(), 0);
  // At the limit in all, and images that declare nothing, are recognized.
  EXPECT_EQ(service_.recognize_all(requests(4, "5000x2000")).size(), 4u);
  EXPECT_EQ(service_.recognize_all(requests(3, "no header")).size(), 3u);
  EXPECT_EQ(model->calls(), 7);
}

TEST_F(RecognitionServiceTest, ARecognitionKeepsTheSnapshotItWasGivenAndItsPrior) {
  const std::shared_ptr<const ServingModel> before = serving_.current();
  GraspDistribution prior = {{"medium_wrap", 0.1},
                             {"power_sphere", 0.2},
                             {"lateral_tripod", 0.3},
                             {"prismatic_2_finger", 0.4}};
  serving_.set_prior("fake", prior, PriorSource::kExplicit, 0);
  auto other = std::make_shared<FakeClassifier>(kLabels, Probabilities{0.7, 0.0, 0.3, 0.0});

  RecognitionRequest request;
  request.image = "image bytes";
  request.object = "teapot";
  const Recognition under_override = service_.recognize(request);
  expect_near_all(under_override.prior, {0.1, 0.2, 0.3, 0.4});
  serve(other);  // swapped in while `before` is still held
  const Recognition old = service_.recognize_all(before, {request}).front();
  EXPECT_EQ(old.model, before);
  expect_near_all(old.classifier, kClassifier);
  expect_near_all(old.prior, {0.25, 0.25, 0.25, 0.25});
  expect_near_all(service_.recognize(request).classifier, {0.7, 0.0, 0.3, 0.0});
}

TEST_F(RecognitionServiceTest, ReportsStageTimings) {
  const Recognition r = recognize("mug");
  std::vector<std::string> stages;
  for (const auto& [stage, ms] : r.timings) {
    stages.push_back(stage);
    EXPECT_GE(ms, 0.0);
  }
  EXPECT_EQ(stages, (std::vector<std::string>{"classify", "database", "fuse", "total"}));
}

}  // namespace
}  // namespace grasp
