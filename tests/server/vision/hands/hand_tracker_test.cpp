#include "hand_tracker.h"

#include <gtest/gtest.h>

#include <vector>

namespace grasp {
namespace {

// A flat hand, fingers up, the middle finger straight above the wrist; `scale` is wrist -> MCP.
std::vector<cv::Point2d> upright_hand(cv::Point2d wrist, double scale) {
  std::vector<cv::Point2d> p(21);
  p[0] = wrist;
  for (int j = 1; j <= 4; ++j) p[j] = wrist + cv::Point2d(-0.3 * j, -0.25 * j) * scale;
  const double xs[] = {-0.2, 0.0, 0.2, 0.4};
  for (int f = 0; f < 4; ++f) {
    for (int j = 0; j < 4; ++j)
      p[5 + 4 * f + j] = wrist + cv::Point2d(xs[f], -1.0 - 0.3 * j) * scale;
  }
  return p;
}

// The palm detector's view of the hand above: its 7 keypoints where the landmarks put them.
PalmDetection palm_on(const std::vector<cv::Point2d>& hand, cv::Point2d shift) {
  PalmDetection palm;
  const int joints[] = {0, 5, 9, 13, 17, 1, 2};
  for (std::size_t k = 0; k < palm.keypoints.size(); ++k)
    palm.keypoints[k] = hand[joints[k]] + shift;
  return palm;
}

Anatomy plausible() {
  Anatomy a;
  a.score = 0.6;
  return a;
}

// The evidence of a look that every rule accepts, for varying one field at a time.
LookEvidence confident_look() {
  LookEvidence e;
  e.presence = 0.99;
  e.anatomy = 0.5;
  e.tilt_degrees = 10;
  e.framing = 1.05;
  e.offset = 0.07;
  e.keypoint_disagreement = 0.03;
  return e;
}

TEST(CropLookCrop, CentresTheImageUnturnedWithAMargin) {
  const HandCrop crop = crop_look_crop({640, 480});
  EXPECT_DOUBLE_EQ(crop.centre.x, 320);
  EXPECT_DOUBLE_EQ(crop.centre.y, 240);
  EXPECT_DOUBLE_EQ(crop.rotation, 0.0);
  EXPECT_NEAR(crop.side, 1.15 * 640, 1e-9);
}

TEST(LookEvidence, MeasuresTiltFramingAndAgreementWithThePalm) {
  const std::vector<cv::Point2d> hand = upright_hand({200, 300}, 100);
  const HandCrop framed = hand_crop_from_landmarks(hand);
  HandCrop looked = framed;
  looked.side = framed.side / 1.25;
  looked.centre += cv::Point2d(0.1 * looked.side, 0);
  const PalmDetection palm = palm_on(hand, {0.05 * looked.side, 0});
  const LookEvidence e = look_evidence(looked, hand, 0.97, plausible(), &palm);
  EXPECT_DOUBLE_EQ(e.presence, 0.97);
  EXPECT_DOUBLE_EQ(e.anatomy, 0.6);
  EXPECT_NEAR(e.tilt_degrees, 0.0, 1e-9);
  EXPECT_NEAR(e.framing, 1.25, 1e-9);
  EXPECT_NEAR(e.offset, 0.1, 1e-9);
  ASSERT_TRUE(e.keypoint_disagreement.has_value());
  EXPECT_NEAR(*e.keypoint_disagreement, 0.05, 1e-9);
  EXPECT_FALSE(look_evidence(looked, hand, 0.97, plausible(), nullptr).keypoint_disagreement);

  // The same skeleton seen through a crop turned half round: the hand is upside down in it.
  looked.rotation = 3.14159265358979323846;
  EXPECT_NEAR(look_evidence(looked, hand, 0.97, plausible(), nullptr).tilt_degrees, 180.0, 1e-6);
}

TEST(CropLookSuffices, OnlyForAConfidentUprightPlausibleHandFillingTheCrop) {
  EXPECT_TRUE(crop_look_suffices(confident_look()));
  const auto with = [](auto change) {
    LookEvidence e = confident_look();
    change(e);
    return crop_look_suffices(e);
  };
  // Measured: right looks reached 0.978; a look at 0.954 was 0.053 off the two-look answer.
  EXPECT_TRUE(with([](LookEvidence& e) { e.presence = 0.978; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.presence = 0.954; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.anatomy = 0.2; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.tilt_degrees = 160; }));  // upside down
  EXPECT_FALSE(with([](LookEvidence& e) { e.framing = 0.5; }));       // a small hand in a frame
  EXPECT_FALSE(with([](LookEvidence& e) { e.framing = 2.0; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.offset = 0.3; }));  // off to one side
  // No detector ran: the crop look does not need its keypoints.
  EXPECT_TRUE(with([](LookEvidence& e) { e.keypoint_disagreement.reset(); }));
}

TEST(FirstLookSuffices, OnlyWhenTheLandmarksAgreeWithTheDetectorsKeypoints) {
  EXPECT_TRUE(first_look_suffices(confident_look()));
  const auto with = [](auto change) {
    LookEvidence e = confident_look();
    change(e);
    return first_look_suffices(e);
  };
  EXPECT_FALSE(with([](LookEvidence& e) { e.keypoint_disagreement.reset(); }));
  // Measured: winners agreed within 0.149, the closest loser (upside down in its crop) at 0.152.
  EXPECT_FALSE(with([](LookEvidence& e) { e.keypoint_disagreement = 0.15; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.presence = 0.9; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.anatomy = 0.1; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.tilt_degrees = 175; }));
  // The detector's crop is framed on the palm, not on the whole hand: its framing is not judged.
  EXPECT_TRUE(with([](LookEvidence& e) { e.framing = 2.0; }));
}

TEST(CandidateQuality, FallsWithDriftAndRanksPoorAnatomyLowerWithoutVetoingIt) {
  Anatomy typical;
  typical.score = 0.6;
  Anatomy poor;
  poor.score = 0.05;
  const double steady = candidate_quality(0.98, 0.01, typical);
  EXPECT_GT(steady, 0.35);  // what the photos' real hands look like: accepted
  // The wrong skeletons measured on apple_grasp.jpg: drift 0.035 and more.
  EXPECT_LT(candidate_quality(0.98, 0.05, typical), 0.2);
  // A steady, confident look whose world landmarks read as implausible (as flexed fingers seen
  // from metres away do) stays a hand, over min_quality, but ranks well below a plausible one.
  const double implausible = candidate_quality(0.98, 0.01, poor);
  EXPECT_LT(implausible, steady / 2);
  EXPECT_GT(implausible, HandTrackerOptions{}.min_quality);
  EXPECT_LT(candidate_quality(0.2, 0.01, typical), 0.2);
}

TEST(FallbackAreas, ZoomIntoTheCentreThenTilesCoveringTheArea) {
  const cv::Rect area(100, 50, 1280, 960);
  const auto areas = fallback_areas(area, 192);
  ASSERT_EQ(areas.size(), 5u);
  EXPECT_EQ(areas[0].first, "centre");
  EXPECT_EQ(areas[0].second, cv::Rect(100 + 400, 50 + 240, 480, 480));
  cv::Mat covered = cv::Mat::zeros(960, 1280, CV_8U);
  for (std::size_t i = 1; i < areas.size(); ++i) {
    const cv::Rect tile = areas[i].second;
    EXPECT_EQ(tile & area, tile) << areas[i].first << " leaves the area";
    EXPECT_LT(tile.area(), area.area() / 3);
    covered(tile - area.tl()).setTo(1);
  }
  EXPECT_EQ(cv::countNonZero(covered), area.area());
}

TEST(FollowHolds, WhileTheHandIsSeenNearWhereItWas) {
  const auto with = [](auto change) {
    LookEvidence e = confident_look();
    change(e);
    return follow_holds(e);
  };
  EXPECT_TRUE(with([](LookEvidence&) {}));
  // MediaPipe's own threshold: a tracked hand is kept down to hand_flag 0.5.
  EXPECT_TRUE(with([](LookEvidence& e) { e.presence = 0.6; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.presence = 0.4; }));
  // Anatomy vetoes only the impossible; the still-image search floors it.
  EXPECT_TRUE(with([](LookEvidence& e) { e.anatomy = 0.1; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.anatomy = 0.0; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.tilt_degrees = 90; }));  // turned away from its crop
  EXPECT_FALSE(with([](LookEvidence& e) { e.framing = 0.4; }));      // collapsed
  EXPECT_FALSE(with([](LookEvidence& e) { e.framing = 2.0; }));
  EXPECT_FALSE(with([](LookEvidence& e) { e.offset = 0.5; }));  // moved off the crop
  EXPECT_TRUE(with([](LookEvidence& e) { e.keypoint_disagreement.reset(); }));  // no detector ran
}

TEST(FallbackAreas, NoneForAnAreaTheDetectorSeesWhole) {
  EXPECT_TRUE(fallback_areas(cv::Rect(0, 0, 192, 150), 192).empty());
  EXPECT_FALSE(fallback_areas(cv::Rect(0, 0, 300, 150), 192).empty());
}

// A 1000x1 image answered 500: its centred half and its tiles were empty, and OpenCV's resize
// asserts on an empty source.
TEST(FallbackAreas, NeverAnEmptyAreaForAThinImage) {
  EXPECT_TRUE(fallback_areas(cv::Rect(0, 0, 1000, 1), 192).empty());
  EXPECT_TRUE(fallback_areas(cv::Rect(0, 0, 1, 32766), 192).empty());
  for (const auto& [name, area] : fallback_areas(cv::Rect(0, 0, 1000, 2), 192)) {
    EXPECT_FALSE(area.empty()) << name;
  }
}

}  // namespace
}  // namespace grasp
