#include "palm_decoding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace grasp {
namespace {

TEST(PalmAnchors, Has2016CentresInTheDetectorsOrder) {
  const std::vector<cv::Point2d> anchors = palm_anchors(192);
  ASSERT_EQ(anchors.size(), 2016u);  // 24x24x2 + 12x12x6
  // Stride 8: 24 cells a side, 2 anchors per cell, row by row.
  EXPECT_DOUBLE_EQ(anchors[0].x, 0.5 / 24);
  EXPECT_DOUBLE_EQ(anchors[0].y, 0.5 / 24);
  EXPECT_EQ(anchors[1], anchors[0]);
  EXPECT_DOUBLE_EQ(anchors[2].x, 1.5 / 24);
  EXPECT_DOUBLE_EQ(anchors[2 * 24].y, 1.5 / 24);
  EXPECT_DOUBLE_EQ(anchors[1151].x, 23.5 / 24);
  EXPECT_DOUBLE_EQ(anchors[1151].y, 23.5 / 24);
  // Stride 16: 12 cells a side, 6 anchors per cell.
  for (int i = 1152; i < 1158; ++i) {
    EXPECT_DOUBLE_EQ(anchors[i].x, 0.5 / 12);
    EXPECT_DOUBLE_EQ(anchors[i].y, 0.5 / 12);
  }
  EXPECT_DOUBLE_EQ(anchors[1158].x, 1.5 / 12);
  EXPECT_DOUBLE_EQ(anchors[2015].x, 11.5 / 12);
  EXPECT_DOUBLE_EQ(anchors[2015].y, 11.5 / 12);
}

TEST(Sigmoid, IsFiniteForExtremeLogits) {
  EXPECT_DOUBLE_EQ(sigmoid(0.0), 0.5);
  EXPECT_NEAR(sigmoid(2.0), 0.880797, 1e-6);
  EXPECT_GT(sigmoid(1e6), 0.999);
  EXPECT_LT(sigmoid(-1e6), 1e-40);
  EXPECT_GE(sigmoid(-1e6), 0.0);
}

TEST(DecodePalms, ReadsBoxAndKeypointsRelativeToTheAnchor) {
  const std::vector<cv::Point2d> anchors = palm_anchors(192);
  std::vector<float> regressors(anchors.size() * 18, 0.0f);
  std::vector<float> logits(anchors.size(), -10.0f);
  const std::size_t hit = 1200;  // a stride-16 anchor
  float* r = &regressors[hit * 18];
  r[0] = 19.2f;  // dx: +0.1
  r[1] = -9.6f;  // dy: -0.05
  r[2] = 38.4f;  // w: 0.2
  r[3] = 57.6f;  // h: 0.3
  for (int k = 0; k < 7; ++k) {
    r[4 + 2 * k] = 1.92f * k;  // kx: +0.01 k
    r[5 + 2 * k] = -3.84f;     // ky: -0.02
  }
  logits[hit] = 2.0f;
  logits[5] = 0.1f;  // sigmoid 0.525: above 0.5

  const std::vector<PalmDetection> found =
      decode_palms(regressors.data(), logits.data(), anchors, 192, 0.6);
  ASSERT_EQ(found.size(), 1u);
  const PalmDetection& d = found[0];
  const cv::Point2d a = anchors[hit];
  EXPECT_NEAR(d.score, 0.880797, 1e-6);
  EXPECT_NEAR(d.box.x + d.box.width / 2, a.x + 0.1, 1e-6);
  EXPECT_NEAR(d.box.y + d.box.height / 2, a.y - 0.05, 1e-6);
  EXPECT_NEAR(d.box.width, 0.2, 1e-6);
  EXPECT_NEAR(d.box.height, 0.3, 1e-6);
  for (int k = 0; k < 7; ++k) {
    EXPECT_NEAR(d.keypoints[k].x, a.x + 0.01 * k, 1e-6) << k;
    EXPECT_NEAR(d.keypoints[k].y, a.y - 0.02, 1e-6) << k;
  }
  EXPECT_EQ(decode_palms(regressors.data(), logits.data(), anchors, 192, 0.5).size(), 2u);
}

PalmDetection palm_at(double x, double y, double side, double score) {
  PalmDetection d;
  d.box = cv::Rect2d(x, y, side, side);
  d.score = score;
  for (auto& k : d.keypoints) k = {x, y};
  return d;
}

TEST(IntersectionOverUnion, OfHalfOverlappingSquares) {
  EXPECT_DOUBLE_EQ(intersection_over_union({0, 0, 2, 2}, {1, 0, 2, 2}), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(intersection_over_union({0, 0, 1, 1}, {5, 5, 1, 1}), 0.0);
  EXPECT_DOUBLE_EQ(intersection_over_union({0, 0, 0, 0}, {0, 0, 0, 0}), 0.0);
}

TEST(NonMaxSuppression, PlainKeepsTheBestOfEachCluster) {
  const std::vector<PalmDetection> kept = non_max_suppression(
      {palm_at(0, 0, 10, 0.7), palm_at(1, 0, 10, 0.9), palm_at(50, 50, 10, 0.6)}, 0.3,
      Suppression::kPlain);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_DOUBLE_EQ(kept[0].score, 0.9);
  EXPECT_DOUBLE_EQ(kept[0].box.x, 1.0);
  EXPECT_DOUBLE_EQ(kept[1].score, 0.6);
}

TEST(NonMaxSuppression, WeightedAveragesTheClusterByScore) {
  const std::vector<PalmDetection> kept = non_max_suppression(
      {palm_at(0, 0, 10, 0.25), palm_at(4, 0, 10, 0.75), palm_at(50, 50, 10, 0.6)}, 0.3,
      Suppression::kWeighted);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_DOUBLE_EQ(kept[0].score, 0.75);  // the best score, not the mean
  EXPECT_DOUBLE_EQ(kept[0].box.x, 3.0);   // (0.25 * 0 + 0.75 * 4) / 1
  EXPECT_DOUBLE_EQ(kept[0].keypoints[3].x, 3.0);
  EXPECT_DOUBLE_EQ(kept[1].box.x, 50.0);
}

TEST(NonMaxSuppression, KeepsBoxesOverlappingAtOrUnderTheThreshold) {
  // IoU of these two is 2/6 = 0.33.
  EXPECT_EQ(
      non_max_suppression({palm_at(0, 0, 2, 0.9), palm_at(1, 0, 2, 0.8)}, 0.34, Suppression::kPlain)
          .size(),
      2u);
  EXPECT_EQ(
      non_max_suppression({palm_at(0, 0, 2, 0.9), palm_at(1, 0, 2, 0.8)}, 0.3, Suppression::kPlain)
          .size(),
      1u);
}

}  // namespace
}  // namespace grasp
