#include "serving_model.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>

#include "error.h"
#include "expect_error.h"
#include "fake_classifier.h"
#include "learned_heads.h"
#include "memory_model_repositories.h"

namespace grasp {
namespace {

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere"};

using test::MemoryPriors;

ServingModel fake(const std::string& fingerprint = "f00d") {
  return serving_model(std::make_shared<test::FakeClassifier>(kLabels, Probabilities{0.6, 0.4},
                                                              Probabilities{0.5, 0.5}),
                       fingerprint);
}

LearnedHead head(int version) { return test::one_feature_head(version, "fake", kLabels); }

TEST(ServingModelTest, NothingIsServedUntilAModelIs) {
  const ServingModelSlot slot;
  EXPECT_EQ(slot.current(), nullptr);
  EXPECT_GRASP_ERROR(slot.require(), ErrorCode::kUnavailable, "the model is still loading");
}

TEST(ServingModelTest, ALearnedHeadCarriesItsBaseAndAFingerprintThatNamesItsVersion) {
  const ServingModel base = fake();
  EXPECT_EQ(base.base, base.classifier);
  EXPECT_EQ(base.head, nullptr);
  const ServingModel learned = serving_model_with_head(base, head(3));
  ASSERT_NE(learned.head, nullptr);
  EXPECT_EQ(learned.head->version, 3);
  EXPECT_EQ(learned.base, base.classifier);
  EXPECT_EQ(learned.info().name, "fake+learned-v3");
  EXPECT_EQ(learned.fingerprint, "f00d-v3");
  EXPECT_EQ(learned.prior, (Probabilities{0.75, 0.25}));
  // A head over a head reads the same base: the versions do not pile up.
  const ServingModel next = serving_model_with_head(learned, head(4));
  EXPECT_EQ(next.base, base.classifier);
  EXPECT_EQ(next.fingerprint, "f00d-v4");
}

TEST(ServingModelTest, AStoredOverrideAppliesWhenItsModelIsServed) {
  MemoryPriors priors;
  priors.put("fake", {{"medium_wrap", 1.0}, {"power_sphere", 3.0}});
  ServingModelSlot slot(&priors);
  slot.serve(fake());
  EXPECT_EQ(slot.current()->prior, (Probabilities{0.25, 0.75}));
  EXPECT_EQ(slot.current()->prior_source, PriorSource::kExplicit);
  // The learned head has another name, so no override.
  slot.serve(serving_model_with_head(*slot.current(), head(1)));
  EXPECT_EQ(slot.current()->prior, (Probabilities{0.75, 0.25}));
  EXPECT_EQ(slot.current()->prior_source, PriorSource::kModel);
}

TEST(ServingModelTest, APriorChangeSwapsAWholeSnapshotAndSparesTheOneAReaderHolds) {
  ServingModelSlot slot;
  slot.serve(fake());
  const auto held = slot.current();
  const auto after = slot.set_prior("fake", {{{"medium_wrap", 3.0}, {"power_sphere", 1.0}}},
                                    PriorSource::kAnnotations, 2);
  EXPECT_EQ(after, slot.current());
  EXPECT_EQ(after->prior, (Probabilities{0.75, 0.25}));
  EXPECT_EQ(after->prior_source, PriorSource::kAnnotations);
  EXPECT_EQ(after->prior_annotations, 2u);
  EXPECT_EQ(held->prior, (Probabilities{0.5, 0.5}));
  EXPECT_EQ(held->prior_source, PriorSource::kModel);
  EXPECT_EQ(after->classifier, held->classifier);
  // Back to the model's own.
  EXPECT_EQ(slot.set_prior("fake", std::nullopt, PriorSource::kModel, 0)->prior,
            (Probabilities{0.5, 0.5}));
}

TEST(ServingModelTest, APriorForAModelNoLongerServedChangesNothing) {
  ServingModelSlot slot;
  slot.serve(fake());
  const auto before = slot.current();
  EXPECT_EQ(slot.set_prior("another", {{{"medium_wrap", 1.0}}}, PriorSource::kExplicit, 0), before);
  EXPECT_EQ(slot.current(), before);
}

TEST(ServingModelTest, AnOverrideThatStarvesALabelLeavesTheModelsOwnPrior) {
  const ServingModel model =
      with_prior(fake(), {{"medium_wrap", 1.0}, {"power_sphere", 0.0}}, PriorSource::kExplicit, 0);
  EXPECT_EQ(model.prior, (Probabilities{0.5, 0.5}));
  EXPECT_EQ(model.prior_source, PriorSource::kExplicit);
}

}  // namespace
}  // namespace grasp
