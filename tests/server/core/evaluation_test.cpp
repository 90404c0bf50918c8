#include "evaluation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "error.h"

namespace grasp {
namespace {

// Six labelled samples whose Table I is worked out by hand below.
std::vector<EvaluationSample> six_samples() {
  //        truth           classifier      affordance      fused
  return {{"medium_wrap", "medium_wrap", "medium_wrap", "medium_wrap"},
          {"medium_wrap", "power_sphere", "medium_wrap", "medium_wrap"},
          {"medium_wrap", "power_sphere", "power_sphere", "power_sphere"},
          {"power_sphere", "power_sphere", "medium_wrap", "power_sphere"},
          {"power_sphere", "medium_wrap", "medium_wrap", "power_sphere"},
          {"lateral_tripod", "medium_wrap", "medium_wrap", "lateral_tripod", false}};
}

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere", "lateral_tripod",
                                          "prismatic_2_finger"};

TEST(Evaluation, TableIMatchesTheNumbersWorkedOutByHand) {
  const EvaluationReport r = evaluate_predictions(six_samples(), kLabels);
  EXPECT_EQ(r.samples, 6u);
  EXPECT_EQ(r.without_affordance, 1u);
  ASSERT_EQ(r.labels, kLabels);

  // Classifier: predicted medium_wrap for samples 1, 5, 6 (right once), power_sphere for 2, 3, 4
  // (right once); lateral_tripod never predicted. Accuracy 2/6.
  EXPECT_DOUBLE_EQ(r.classifier.accuracy, 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(r.classifier.per_label[0].precision, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.classifier.per_label[0].recall, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.classifier.per_label[1].precision, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.classifier.per_label[1].recall, 1.0 / 2.0);
  EXPECT_TRUE(std::isnan(r.classifier.per_label[2].precision));  // never predicted
  EXPECT_DOUBLE_EQ(r.classifier.per_label[2].recall, 0.0);
  EXPECT_TRUE(std::isnan(r.classifier.per_label[3].recall));  // no sample of this type
  EXPECT_EQ(r.classifier.per_label[3].support, 0u);

  // Affordance: medium_wrap for 1, 2, 4, 5, 6 (right twice), power_sphere for 3 (wrong).
  EXPECT_DOUBLE_EQ(r.affordance.accuracy, 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(r.affordance.per_label[0].precision, 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(r.affordance.per_label[0].recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.affordance.per_label[1].precision, 0.0);

  // Fused: right on 1, 2, 4, 5, 6; wrong on 3 (said power_sphere). Accuracy 5/6.
  EXPECT_DOUBLE_EQ(r.fused.accuracy, 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(r.fused.per_label[0].precision, 1.0);
  EXPECT_DOUBLE_EQ(r.fused.per_label[0].recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.fused.per_label[1].precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.fused.per_label[1].recall, 1.0);
  EXPECT_DOUBLE_EQ(r.fused.per_label[2].precision, 1.0);

  // Confusion rows are truths, columns predictions.
  EXPECT_EQ(r.fused.confusion[0][0], 2u);
  EXPECT_EQ(r.fused.confusion[0][1], 1u);
  EXPECT_EQ(r.classifier.confusion[2][0], 1u);
}

TEST(Evaluation, LabelsOutsideTheModelAreAppendedInFirstSeenOrder) {
  const EvaluationReport r =
      evaluate_predictions({{"tripod", "medium_wrap", "quadpod", "tripod"}}, {"medium_wrap"});
  EXPECT_EQ(r.labels, (std::vector<std::string>{"medium_wrap", "tripod", "quadpod"}));
  EXPECT_DOUBLE_EQ(r.fused.accuracy, 1.0);
}

TEST(Evaluation, TheTablePrintsNaNWherePrecisionIsUndefined) {
  const std::string table = format_report(evaluate_predictions(six_samples(), kLabels));
  EXPECT_NE(table.find("lateral_tripod"), std::string::npos);
  EXPECT_NE(table.find("NaN"), std::string::npos);
  EXPECT_NE(table.find("0.83"), std::string::npos) << table;  // fused accuracy 5/6
  EXPECT_NE(table.find("1 without a usable affordance"), std::string::npos);
  EXPECT_NE(format_confusion(evaluate_predictions(six_samples(), kLabels)).find("fused"),
            std::string::npos);
}

TEST(Evaluation, NoSamplesIsAnError) {
  try {
    evaluate_predictions({}, kLabels);
    FAIL() << "evaluated nothing";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
  }
}

}  // namespace
}  // namespace grasp
