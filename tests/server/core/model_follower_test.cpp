#include "model_follower.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>

#include "fake_classifier.h"
#include "learned_heads.h"
#include "memory_model_repositories.h"

namespace grasp {
namespace {

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere"};

// A base whose learned heads read one feature.
ServingModel fake() {
  auto classifier = std::make_shared<test::FakeClassifier>(kLabels, Probabilities{0.6, 0.4},
                                                           Probabilities{0.5, 0.5});
  classifier->set_feature_dimensions(1);
  return serving_model(std::move(classifier), "f00d");
}

LearnedHead head(std::size_t dimensions = 1) {
  return test::blank_head("fake", kLabels, dimensions, 0.5);
}

// Another server's writes, as the store's notifications count them.
class FollowerTest : public ::testing::Test {
 protected:
  void SetUp() override { serving_.serve(fake()); }
  void another_server_trains(std::size_t dimensions = 1) {
    heads_.save(head(dimensions));
    ++changes_["learned_heads"];
  }

  test::MemoryHeads heads_;
  test::MemoryPriors priors_;
  ServingModelSlot serving_{&priors_};
  std::map<std::string, std::int64_t, std::less<>> changes_;
  ModelFollower follower_{serving_, heads_, priors_, [this](std::string_view table) {
                            const auto it = changes_.find(table);
                            return it == changes_.end() ? 0 : it->second;
                          }};
};

TEST_F(FollowerTest, NothingChangedServesNothingNew) {
  const auto before = serving_.current();
  EXPECT_FALSE(follower_.poll());
  EXPECT_EQ(serving_.current(), before);
}

TEST_F(FollowerTest, AHeadAnotherServerTrainedIsServedOverTheSameBase) {
  another_server_trains();
  EXPECT_TRUE(follower_.poll());
  const auto current = serving_.current();
  ASSERT_NE(current->head, nullptr);
  EXPECT_EQ(current->head->version, 1);
  EXPECT_EQ(current->fingerprint, "f00d-v1");
  EXPECT_FALSE(follower_.poll()) << "the same change is followed once";
  another_server_trains();
  EXPECT_TRUE(follower_.poll());
  EXPECT_EQ(serving_.current()->head->version, 2);
  EXPECT_EQ(serving_.current()->base, current->base) << "heads do not pile up";
}

// DELETE /v1/models/head on another server: the head before it is served here, then the base.
TEST_F(FollowerTest, AHeadRetiredElsewhereGivesBackTheOneBeforeItThenTheBase) {
  another_server_trains();
  another_server_trains();
  EXPECT_TRUE(follower_.poll());
  EXPECT_EQ(serving_.current()->head->version, 2);
  heads_.retire(2);
  ++changes_["learned_heads"];
  EXPECT_TRUE(follower_.poll());
  EXPECT_EQ(serving_.current()->head->version, 1);
  heads_.retire(1);
  ++changes_["learned_heads"];
  EXPECT_TRUE(follower_.poll());
  EXPECT_EQ(serving_.current()->head, nullptr);
  EXPECT_EQ(serving_.current()->fingerprint, "f00d");
  EXPECT_FALSE(follower_.poll());
}

TEST_F(FollowerTest, AHeadThatReadsOtherFeaturesIsNotServed) {
  another_server_trains(7);
  EXPECT_FALSE(follower_.poll());
  EXPECT_EQ(serving_.current()->head, nullptr);
  // Nor does it take away the head served (a server of another version trained it).
  another_server_trains();
  EXPECT_TRUE(follower_.poll());
  another_server_trains(7);
  EXPECT_FALSE(follower_.poll());
  EXPECT_EQ(serving_.current()->head->version, 2);
}

TEST_F(FollowerTest, APriorSetOrClearedElsewhereIsServedHere) {
  priors_.put("fake", {{"medium_wrap", 1.0}, {"power_sphere", 3.0}});
  ++changes_["model_priors"];
  EXPECT_TRUE(follower_.poll());
  EXPECT_EQ(serving_.current()->prior, (Probabilities{0.25, 0.75}));
  EXPECT_EQ(serving_.current()->prior_source, PriorSource::kExplicit);
  priors_.remove("fake");
  ++changes_["model_priors"];
  EXPECT_TRUE(follower_.poll());
  EXPECT_EQ(serving_.current()->prior_source, PriorSource::kModel);
  EXPECT_EQ(serving_.current()->prior, (Probabilities{0.5, 0.5}));
}

}  // namespace
}  // namespace grasp
