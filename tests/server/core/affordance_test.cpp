#include "affordance.h"

#include <gtest/gtest.h>

namespace grasp {
namespace {

ObjectAffordance with_counts(GraspDistribution counts) {
  ObjectAffordance object;
  object.name = "mug";
  object.counts = std::move(counts);
  return object;
}

TEST(AffordanceOf, VariedIsNormalizedCounts) {
  const auto p =
      affordance_of(with_counts({{"medium_wrap", 3}, {"tripod", 1}}), AffordanceKind::kVaried);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_DOUBLE_EQ(p.at("medium_wrap"), 0.75);
  EXPECT_DOUBLE_EQ(p.at("tripod"), 0.25);
}

TEST(AffordanceOf, UniformIsEqualWeightOverEveryObservedType) {
  const auto p = affordance_of(with_counts({{"medium_wrap", 3}, {"tripod", 1}, {"lateral", 6}}),
                               AffordanceKind::kUniform);
  ASSERT_EQ(p.size(), 3u);
  for (const auto& [grasp, value] : p) EXPECT_DOUBLE_EQ(value, 1.0 / 3) << grasp;
}

TEST(AffordanceOf, AnExplicitDistributionTakesPrecedence) {
  ObjectAffordance object = with_counts({{"medium_wrap", 3}});
  object.distribution = GraspDistribution{{"tripod", 2}, {"lateral", 2}, {"ring", 0}};
  const auto varied = affordance_of(object, AffordanceKind::kVaried);
  ASSERT_EQ(varied.size(), 2u);  // zero entries are dropped
  EXPECT_DOUBLE_EQ(varied.at("tripod"), 0.5);
  EXPECT_EQ(varied.count("medium_wrap"), 0u);
  EXPECT_STREQ(affordance_source(object), "distribution");
  EXPECT_STREQ(affordance_source(with_counts({{"tripod", 1}})), "counts");
}

TEST(AffordanceOf, NothingObservedIsEmpty) {
  EXPECT_TRUE(affordance_of(with_counts({}), AffordanceKind::kVaried).empty());
  EXPECT_TRUE(affordance_of(with_counts({}), AffordanceKind::kUniform).empty());
}

TEST(ParseAffordanceKind, AcceptsBothKindsForgivinglyAndTheReferenceSpelling) {
  EXPECT_EQ(parse_affordance_kind("varied"), AffordanceKind::kVaried);
  EXPECT_EQ(parse_affordance_kind("Uniform"), AffordanceKind::kUniform);
  EXPECT_EQ(parse_affordance_kind("uniformal"), AffordanceKind::kUniform);
  EXPECT_FALSE(parse_affordance_kind("both"));
  EXPECT_FALSE(parse_affordance_kind(""));
  EXPECT_STREQ(to_string(AffordanceKind::kUniform), "uniform");
}

}  // namespace
}  // namespace grasp
