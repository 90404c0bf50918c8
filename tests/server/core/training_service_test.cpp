// TrainingService on SQLite :memory: with a fake classifier: a job told to stop part-way.
#include "training_service.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fake_classifier.h"
#include "sql_annotation_repository.h"
#include "sql_model_repositories.h"
#include "store_connection.h"

namespace grasp {
namespace {

// The store, with a hook run when the job lists the annotations (on the job's own thread).
class HookedAnnotations : public AnnotationRepository {
 public:
  explicit HookedAnnotations(AnnotationRepository& inner) : inner_(inner) {}
  Annotation add(const Annotation& annotation) override { return inner_.add(annotation); }
  std::optional<Annotation> get(std::int64_t id) const override { return inner_.get(id); }
  std::vector<Annotation> list(const AnnotationFilter& filter) const override {
    if (on_list) on_list();
    return inner_.list(filter);
  }
  std::size_t count(const AnnotationFilter& filter) const override { return inner_.count(filter); }
  bool remove(std::int64_t id) override { return inner_.remove(id); }
  std::vector<Annotation> replace_sources(const std::vector<Annotation>& annotations,
                                          const std::vector<std::string>& removed) override {
    return inner_.replace_sources(annotations, removed);
  }
  std::size_t remove_source(const std::string& source) override {
    return inner_.remove_source(source);
  }
  ObjectAffordance rebuild_counts(const std::string& object, const AnnotationFilter& filter,
                                  const Precondition& precondition) override {
    return inner_.rebuild_counts(object, filter, precondition);
  }
  std::function<void()> on_list;

 private:
  AnnotationRepository& inner_;
};

// A server that stops while a job runs must not wait for it to run its course, nor have it swap
// a head in afterwards: the job fails at its next step, and none starts after.
TEST(TrainingServiceTest, AJobToldToStopPartWayFailsAndSwapsNothingIn) {
  const std::vector<std::string> labels = {"medium_wrap", "power_sphere"};
  auto classifier = std::make_shared<test::FakeClassifier>(labels, Probabilities{0.5, 0.5});
  classifier->set_feature_dimensions(2);
  ServingModelSlot serving;
  serving.serve(serving_model(classifier, ""));
  auto connection = std::make_shared<StoreConnection>(":memory:", StoreConnection::Options{false});
  SqlAnnotationRepository store{connection};
  SqlLearnedHeadRepository heads{connection};
  for (int i = 0; i < 40; ++i) {  // two separable clusters: a head would be learned and accepted
    Annotation a;
    a.object = "widget";
    a.grasp = labels[i % 2];
    a.subject = "s" + std::to_string(i % 4);
    a.source = "test#" + std::to_string(i);
    a.image_sha256 = std::string(63, '0') + std::to_string(i % 10);
    a.feature_model = "fake";
    a.features = {i % 2 == 0 ? 1.0f : -1.0f, 0.01f * static_cast<float>(i)};
    a.classifier = {{"medium_wrap", 0.5}, {"power_sphere", 0.5}};
    a.purpose = AnnotationPurpose::kTraining;
    store.add(a);
  }
  HookedAnnotations hooked{store};
  TrainingService training{serving, hooked, heads};
  hooked.on_list = [&training] { training.stop(); };  // once the job has begun
  ASSERT_EQ(training.start(TrainingRequest{}).state, TrainingStatus::State::kRunning);
  training.wait();
  const TrainingStatus stopped = training.status();
  EXPECT_EQ(stopped.state, TrainingStatus::State::kFailed) << stopped.stage;
  EXPECT_NE(stopped.error.find("the server is stopping"), std::string::npos) << stopped.error;
  EXPECT_EQ(serving.require()->info().name, "fake") << "no head swapped in";
  try {
    training.start(TrainingRequest{});
    ADD_FAILURE() << "a job started after stop()";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
  }
}

}  // namespace
}  // namespace grasp
