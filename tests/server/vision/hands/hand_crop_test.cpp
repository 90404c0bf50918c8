#include "hand_crop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

PalmDetection palm(cv::Point2d wrist, cv::Point2d middle_mcp, cv::Rect2d box) {
  PalmDetection d;
  d.box = box;
  d.score = 0.9;
  for (auto& k : d.keypoints) k = (wrist + middle_mcp) / 2;
  d.keypoints[kPalmKeypointWrist] = wrist;
  d.keypoints[kPalmKeypointMiddleMcp] = middle_mcp;
  return d;
}

TEST(UprightRotation, TurnsEachDirectionToPointUp) {
  EXPECT_NEAR(upright_rotation({0, 10}, {0, 0}), 0.0, 1e-12);            // already up
  EXPECT_NEAR(upright_rotation({0, 0}, {10, 0}), kPi / 2, 1e-12);        // right
  EXPECT_NEAR(upright_rotation({10, 0}, {0, 0}), -kPi / 2, 1e-12);       // left
  EXPECT_NEAR(std::abs(upright_rotation({0, 0}, {0, 10})), kPi, 1e-12);  // down
}

TEST(HandCropFromPalm, ShiftsTowardTheFingersAndScalesTheBox) {
  // Fingers pointing right: the crop moves right by half the box height.
  const HandCrop crop = hand_crop_from_palm(palm({100, 200}, {140, 200}, {90, 170, 60, 60}));
  EXPECT_NEAR(crop.rotation, kPi / 2, 1e-12);
  EXPECT_NEAR(crop.centre.x, 120 + 30, 1e-9);
  EXPECT_NEAR(crop.centre.y, 200, 1e-9);
  EXPECT_NEAR(crop.side, 2.6 * 60, 1e-9);
}

TEST(HandCropFromPalm, ExtraRotationTurnsTheShiftToo) {
  const PalmDetection up = palm({100, 200}, {100, 160}, {70, 150, 60, 60});
  const HandCrop straight = hand_crop_from_palm(up);
  EXPECT_NEAR(straight.centre.y, 180 - 30, 1e-9);
  const HandCrop flipped = hand_crop_from_palm(up, kPi);
  EXPECT_NEAR(std::abs(flipped.rotation), kPi, 1e-12);
  EXPECT_NEAR(flipped.centre.x, 100, 1e-9);
  EXPECT_NEAR(flipped.centre.y, 180 + 30, 1e-9);
}

TEST(CropMaps, InvertEachOther) {
  const HandCrop crop{{321.5, 123.25}, 287.0, 0.7};
  const cv::Matx23d forward = crop_to_image(crop, 224);
  const cv::Matx23d back = image_to_crop(crop, 224);
  for (const cv::Point2d p : {cv::Point2d(0, 0), cv::Point2d(224, 0), cv::Point2d(17.5, 200)}) {
    const cv::Point2d q = apply(back, apply(forward, p));
    EXPECT_NEAR(q.x, p.x, 1e-9);
    EXPECT_NEAR(q.y, p.y, 1e-9);
  }
  // The crop's centre is the crop's middle; its top is toward the fingers.
  const cv::Point2d centre = apply(forward, {112, 112});
  EXPECT_NEAR(centre.x, crop.centre.x, 1e-9);
  EXPECT_NEAR(centre.y, crop.centre.y, 1e-9);
  const cv::Point2d top = apply(forward, {112, 0});
  EXPECT_NEAR(top.x - crop.centre.x, std::sin(0.7) * crop.side / 2, 1e-9);
  EXPECT_NEAR(top.y - crop.centre.y, -std::cos(0.7) * crop.side / 2, 1e-9);
}

// Finds the brightest pixel, refined to the centroid of its neighbourhood.
cv::Point2d bright_spot(const cv::Mat& bgr) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::Point peak;
  cv::minMaxLoc(gray, nullptr, nullptr, nullptr, &peak);
  const cv::Rect window = cv::Rect(peak.x - 6, peak.y - 6, 13, 13) & cv::Rect({0, 0}, gray.size());
  const cv::Moments m = cv::moments(gray(window));
  return {window.x + m.m10 / m.m00, window.y + m.m01 / m.m00};
}

TEST(WarpHandCrop, RoundTripsAPointThroughTheWarpedPixels) {
  // A dot where a fingertip would be; warp the crop, find the dot in it, map it back.
  cv::Mat image = cv::Mat::zeros(480, 640, CV_8UC3);
  const cv::Point2d dot(402, 151);
  cv::circle(image, dot, 3, cv::Scalar::all(255), cv::FILLED, cv::LINE_AA);
  const HandCrop crop = hand_crop_from_palm(palm({330, 260}, {370, 200}, {310, 190, 90, 90}));
  const cv::Mat warped = warp_hand_crop(image, crop, 224);
  ASSERT_EQ(warped.size(), cv::Size(224, 224));
  const cv::Point2d in_crop = bright_spot(warped);
  // Fingers point up in the crop: the dot, beyond the middle MCP, lies in its upper half.
  EXPECT_LT(in_crop.y, 112);
  const cv::Point2d back = apply(crop_to_image(crop, 224), in_crop);
  EXPECT_NEAR(back.x, dot.x, 1.0);
  EXPECT_NEAR(back.y, dot.y, 1.0);
}

std::vector<cv::Point2d> upright_hand(cv::Point2d wrist, double scale) {
  // A flat hand, fingers up: wrist, then per finger MCP..tip, thumb to the left.
  std::vector<cv::Point2d> p(21);
  p[0] = wrist;
  for (int j = 1; j <= 4; ++j) p[j] = wrist + cv::Point2d(-0.3 * j, -0.25 * j) * scale;
  const double xs[] = {-0.2, 0.0, 0.2, 0.4};  // the middle finger straight above the wrist
  for (int f = 0; f < 4; ++f) {
    for (int j = 0; j < 4; ++j)
      p[5 + 4 * f + j] = wrist + cv::Point2d(xs[f], -1.0 - 0.3 * j) * scale;
  }
  return p;
}

TEST(HandCropFromLandmarks, FramesAnUprightHandUpright) {
  const HandCrop crop = hand_crop_from_landmarks(upright_hand({200, 300}, 100));
  EXPECT_NEAR(crop.rotation, 0.0, 1e-9);
  EXPECT_GT(crop.side, 2.0 * 100);  // spans at least the palm, twice
  EXPECT_LT(crop.centre.y, 300);    // above the wrist, toward the fingers
}

TEST(HandCropFromLandmarks, FollowsTheHandWhenItIsTurned) {
  std::vector<cv::Point2d> turned = upright_hand({0, 0}, 100);
  for (auto& p : turned) p = cv::Point2d(-p.y, p.x) + cv::Point2d(300, 200);  // fingers right
  const HandCrop crop = hand_crop_from_landmarks(turned);
  EXPECT_NEAR(crop.rotation, kPi / 2, 1e-9);
  EXPECT_GT(crop.centre.x, 300);
}

}  // namespace
}  // namespace grasp
