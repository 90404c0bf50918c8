// A generated demonstration set where the grasp depends on the task: the same object is grasped
// one way to drink and another to hang. Fused with p(g|o,t) the answers must beat fused with
// p(g|o), the object's affordance over every task (the sum of its tasks' counts).
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "fake_classifier.h"
#include "memory_repository.h"
#include "recognition_service.h"

namespace grasp {
namespace {

const std::vector<std::string> kLabels = {
    "medium_wrap",    "fixed_hook",         "lateral",        "index_finger_extension",
    "small_diameter", "prismatic_2_finger", "writing_tripod", "tripod"};

struct TaskCounts {
  std::string task;
  GraspDistribution counts;
};

struct DemoObject {
  std::string name;
  std::vector<TaskCounts> tasks;
};

const std::vector<DemoObject>& demo_objects() {
  static const std::vector<DemoObject> kObjects = {
      {"mug",
       {{"drink", {{"medium_wrap", 8}, {"lateral", 2}}},
        {"hang", {{"fixed_hook", 7}, {"prismatic_2_finger", 3}}}}},
      {"knife",
       {{"cut", {{"index_finger_extension", 7}, {"small_diameter", 3}}},
        {"hand_over", {{"prismatic_2_finger", 6}, {"lateral", 4}}}}},
      {"pen",
       {{"write", {{"writing_tripod", 9}, {"tripod", 1}}},
        {"hand_over", {{"prismatic_2_finger", 5}, {"lateral", 5}}}}},
      {"kettle",
       {{"pour", {{"medium_wrap", 6}, {"fixed_hook", 4}}},
        {"hand_over", {{"small_diameter", 6}, {"medium_wrap", 4}}}}},
  };
  return kObjects;
}

std::size_t label_index(const std::string& grasp) {
  return static_cast<std::size_t>(std::find(kLabels.begin(), kLabels.end(), grasp) -
                                  kLabels.begin());
}

// A uniform number in [0, 1) from the generator's bits, the same on every standard library.
double uniform(std::mt19937& rng) { return rng() / 4294967296.0; }

std::string sample(const GraspDistribution& counts, std::mt19937& rng) {
  double total = 0.0;
  for (const auto& [grasp, count] : counts) total += count;
  double u = uniform(rng) * total;
  for (const auto& [grasp, count] : counts) {
    if ((u -= count) < 0.0) return grasp;
  }
  return counts.rbegin()->first;
}

// p(g|i) noisy around the true grasp: right about half the time on its own.
Probabilities noisy_classifier(std::size_t truth, std::mt19937& rng) {
  Probabilities p(kLabels.size());
  double sum = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    p[k] = std::exp(2.2 * uniform(rng) + (k == truth ? 1.0 : 0.0));
    sum += p[k];
  }
  for (double& v : p) v /= sum;
  return p;
}

TEST(TaskFusion, TheTasksAffordanceBeatsTheObjectsOnAGeneratedDemonstrationSet) {
  test::MemoryRepository repository;
  for (const DemoObject& demo : demo_objects()) {
    ObjectAffordance object;
    object.name = demo.name;
    for (const TaskCounts& task : demo.tasks) {
      object.tasks.push_back({task.task, task.counts, std::nullopt, 0});
      for (const auto& [grasp, count] : task.counts) object.counts[grasp] += count;
    }
    repository.add(object);
  }
  ServingModelSlot serving;
  serving.serve(serving_model(
      std::make_shared<test::FakeClassifier>(kLabels, Probabilities(kLabels.size(), 0.125)), ""));
  const ObjectLookup lookup(repository);
  const RecognitionService service(serving, lookup);

  std::mt19937 rng(18);
  constexpr int kSamples = 4000;
  int classifier_right = 0, object_right = 0, task_right = 0;
  for (int n = 0; n < kSamples; ++n) {
    const DemoObject& demo = demo_objects()[rng() % demo_objects().size()];
    const TaskCounts& task = demo.tasks[rng() % demo.tasks.size()];
    const std::size_t truth = label_index(sample(task.counts, rng));
    ClassifierOutput output;
    output.probabilities = noisy_classifier(truth, rng);
    classifier_right += argmax(output.probabilities) == truth;

    RecognitionRequest request;
    request.object = demo.name;
    const Recognition without = service.fuse(serving.current(), output, request);
    EXPECT_FALSE(without.affordance_task);
    request.task = task.task;
    const Recognition with = service.fuse(serving.current(), output, request);
    ASSERT_EQ(with.affordance_task, task.task);
    object_right += without.best == truth;
    task_right += with.best == truth;
  }
  const double classifier = classifier_right / double(kSamples);
  const double without_task = object_right / double(kSamples);
  const double with_task = task_right / double(kSamples);
  std::cout << "generated demonstrations: " << kSamples << ", accuracy: classifier alone "
            << classifier * 100 << "%, fused with p(g|o) " << without_task * 100
            << "%, fused with p(g|o,t) " << with_task * 100 << "%\n";
  EXPECT_GT(without_task, classifier);
  EXPECT_GT(with_task, without_task + 0.05);
}

}  // namespace
}  // namespace grasp
