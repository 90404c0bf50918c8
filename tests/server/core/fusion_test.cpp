#include "fusion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace grasp {
namespace {

void expect_near_all(const Probabilities& actual, const Probabilities& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(actual[i], expected[i], 1e-12) << "entry " << i;
  }
}

void expect_finite_distribution(const Probabilities& p) {
  double sum = 0.0;
  for (double v : p) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0);
    sum += v;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

const Probabilities kUniform4 = {0.25, 0.25, 0.25, 0.25};

TEST(FusePosterior, MultipliesClassifierAndAffordanceUnderAUniformPrior) {
  // 0.5·0.1, 0.3·0.6, 0.2·0.3, 0·0 -> 0.05, 0.18, 0.06, 0 over 0.29.
  const FusionResult r = fuse_posterior({0.5, 0.3, 0.2, 0.0}, {0.1, 0.6, 0.3, 0.0}, kUniform4);
  expect_near_all(r.posterior, {0.05 / 0.29, 0.18 / 0.29, 0.06 / 0.29, 0.0});
  EXPECT_FALSE(r.affordance_conflict);
  EXPECT_EQ(argmax(r.posterior), 1u);
}

TEST(FusePosterior, ANonUniformPriorDivides) {
  // Equal evidence from image and object; the prior favours label 0 four to one, so dividing by
  // it turns the answer towards label 1: (0.25/0.8, 0.25/0.2) = (0.3125, 1.25) -> (0.2, 0.8).
  const FusionResult r = fuse_posterior({0.5, 0.5}, {0.5, 0.5}, {0.8, 0.2});
  expect_near_all(r.posterior, {0.2, 0.8});
  EXPECT_EQ(argmax(r.posterior), 1u);
}

TEST(FusePosterior, AffordanceEqualToThePriorGivesTheClassifier) {
  const Probabilities classifier = {0.7, 0.2, 0.1};
  const Probabilities prior = {0.5, 0.3, 0.2};
  expect_near_all(fuse_posterior(classifier, prior, prior).posterior, classifier);
}

TEST(FusePosterior, DisjointSupportIsDefinedAndFlaggedNeverNaN) {
  // The classifier sees only labels 0 and 1, the object allows only 2 and 3: the exact product
  // is zero everywhere. The answer is the limit of smoothing the affordance toward uniform.
  const FusionResult r = fuse_posterior({0.6, 0.4, 0.0, 0.0}, {0.0, 0.0, 0.5, 0.5}, kUniform4);
  EXPECT_TRUE(r.affordance_conflict);
  expect_finite_distribution(r.posterior);
  expect_near_all(r.posterior, {0.6, 0.4, 0.0, 0.0});
  EXPECT_EQ(argmax(r.posterior), 0u);
}

TEST(FusePosterior, DisjointSupportUnderANonUniformPriorIsClassifierOverPrior) {
  // c/p = (0.5/0.8, 0.5/0.1, 0) = (0.625, 5, 0), over 5.625.
  const FusionResult r = fuse_posterior({0.5, 0.5, 0.0}, {0.0, 0.0, 1.0}, {0.8, 0.1, 0.1});
  EXPECT_TRUE(r.affordance_conflict);
  expect_near_all(r.posterior, {0.625 / 5.625, 5.0 / 5.625, 0.0});
}

TEST(FusePosterior, TheConflictAnswerIsTheLimitOfSmoothing) {
  const Probabilities classifier = {0.6, 0.4, 0.0, 0.0};
  const Probabilities affordance = {0.0, 0.0, 0.5, 0.5};
  const FusionResult limit = fuse_posterior(classifier, affordance, kUniform4);
  const FusionResult smoothed =
      fuse_posterior(classifier, smooth_toward_uniform(affordance, 1e-6), kUniform4);
  EXPECT_FALSE(smoothed.affordance_conflict);
  for (std::size_t i = 0; i < classifier.size(); ++i) {
    EXPECT_NEAR(smoothed.posterior[i], limit.posterior[i], 1e-9);
  }
}

TEST(FusePosterior, TinyProductsDoNotUnderflow) {
  // 1e-200 · 1e-200 underflows a double; in log space the ratio 1:3 survives.
  const FusionResult r = fuse_posterior({1e-200, 3e-200, 1.0 - 4e-200}, {1e-200, 1e-200, 0.0},
                                        {1.0 / 3, 1.0 / 3, 1.0 / 3});
  EXPECT_FALSE(r.affordance_conflict);
  expect_near_all(r.posterior, {0.25, 0.75, 0.0});
}

TEST(FusePosterior, OneCertainLabelWins) {
  const FusionResult r = fuse_posterior({0.0, 1.0, 0.0}, {0.2, 0.3, 0.5}, {0.2, 0.3, 0.5});
  expect_near_all(r.posterior, {0.0, 1.0, 0.0});
}

TEST(SmoothTowardUniform, MixesInUniformByAlpha) {
  expect_near_all(smooth_toward_uniform({1.0, 0.0, 0.0, 0.0}, 0.2), {0.85, 0.05, 0.05, 0.05});
  expect_near_all(smooth_toward_uniform({0.3, 0.7}, 0.0), {0.3, 0.7});
  expect_near_all(smooth_toward_uniform({0.3, 0.7}, 1.0), {0.5, 0.5});
}

TEST(SmoothTowardUniform, SmoothingChangesTheFusedAnswer) {
  // Without smoothing the object forbids label 0 outright; with alpha 0.5 it only discourages it.
  const Probabilities classifier = {0.9, 0.1};
  const Probabilities affordance = {0.0, 1.0};
  const Probabilities prior = {0.5, 0.5};
  EXPECT_EQ(argmax(fuse_posterior(classifier, affordance, prior).posterior), 1u);
  // smoothed = (0.25, 0.75): 0.9·0.25 = 0.225 against 0.1·0.75 = 0.075 -> (0.75, 0.25).
  const FusionResult r = fuse_posterior(classifier, smooth_toward_uniform(affordance, 0.5), prior);
  expect_near_all(r.posterior, {0.75, 0.25});
}

TEST(Normalized, ScalesToOneAndRefusesZeroOrNonFiniteSums) {
  expect_near_all(*normalized({1.0, 3.0}), {0.25, 0.75});
  EXPECT_FALSE(normalized({0.0, 0.0}));
  EXPECT_FALSE(normalized({}));
  EXPECT_FALSE(normalized({1.0, std::numeric_limits<double>::infinity()}));
  EXPECT_FALSE(normalized({1.0, std::nan("")}));
}

TEST(OverLabels, RestrictsToTheModelsLabelsAndRenormalizes) {
  const GraspDistribution affordance = {{"medium_wrap", 0.5}, {"tripod", 0.25}, {"lateral", 0.25}};
  const auto p = over_labels(affordance, {"tripod", "medium_wrap", "power_sphere"});
  ASSERT_TRUE(p);
  // lateral is not a label: 0.25 and 0.5 of the remaining 0.75.
  expect_near_all(*p, {1.0 / 3, 2.0 / 3, 0.0});
}

TEST(OverLabels, NoMassOnAnyLabelIsNullopt) {
  EXPECT_FALSE(over_labels({{"lateral", 1.0}}, {"tripod", "medium_wrap"}));
  EXPECT_FALSE(over_labels({}, {"tripod"}));
}

TEST(Argmax, TakesTheFirstOfEquals) {
  EXPECT_EQ(argmax({0.1, 0.4, 0.4, 0.1}), 1u);
  EXPECT_EQ(argmax({0.9}), 0u);
}

}  // namespace
}  // namespace grasp
