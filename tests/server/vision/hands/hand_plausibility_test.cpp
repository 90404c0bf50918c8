#include "hand_plausibility.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPalm = 0.09;  // wrist -> middle MCP, metres

struct Pose {
  // Flexion of MCP, PIP, DIP per finger (index..pinky), degrees, toward +z.
  std::array<std::array<double, 3>, 4> flexion{};
  std::array<double, 3> lengths_scale{1, 1, 1};  // of the index finger's phalanges
};

// A right-ish hand in its own frame: palm in the z = 0 plane, fingers toward -y.
std::vector<Point3> make_hand(const Pose& pose) {
  std::vector<Point3> p(21);
  const double mcp[4][2] = {{-0.02, -0.085}, {0.0, -0.09}, {0.018, -0.083}, {0.034, -0.075}};
  const double phalanges[4][3] = {
      {0.44, 0.26, 0.22}, {0.49, 0.30, 0.23}, {0.45, 0.29, 0.23}, {0.35, 0.21, 0.21}};
  for (int f = 0; f < 4; ++f) {
    Point3 at{mcp[f][0], mcp[f][1], 0.0};
    p[5 + 4 * f] = at;
    double angle = 0.0;
    for (int j = 0; j < 3; ++j) {
      angle += pose.flexion[f][j] * kPi / 180.0;
      double length = phalanges[f][j] * kPalm;
      if (f == 0) length *= pose.lengths_scale[j];
      at = {at.x, at.y - length * std::cos(angle), at.z + length * std::sin(angle)};
      p[6 + 4 * f + j] = at;
    }
  }
  const double thumb[4] = {0.40, 0.42, 0.34, 0.28};
  Point3 at{0, 0, 0};
  for (int j = 0; j < 4; ++j) {
    at = {at.x - 0.6 * thumb[j] * kPalm, at.y - 0.8 * thumb[j] * kPalm, at.z};
    p[1 + j] = at;
  }
  return p;
}

Pose curled(double degrees) {
  Pose pose;
  for (auto& finger : pose.flexion) finger = {degrees, degrees, degrees};
  return pose;
}

TEST(AssessAnatomy, ATypicalHandScoresHigh) {
  const Anatomy a = assess_anatomy(make_hand(curled(20)));
  EXPECT_LT(a.bone_length_error, 0.1);
  EXPECT_EQ(a.implausible_joints, 0);
  EXPECT_EQ(a.crossed_fingers, 0);
  EXPECT_GT(a.score, 0.7);
}

TEST(AssessAnatomy, AFingerBentBackwardIsImplausible) {
  Pose pose = curled(30);
  pose.flexion[1][1] = -60;  // middle PIP against the way the hand curls
  const Anatomy a = assess_anatomy(make_hand(pose));
  EXPECT_EQ(a.implausible_joints, 1);
  EXPECT_LT(a.score, assess_anatomy(make_hand(curled(30))).score * 0.6);
}

TEST(AssessAnatomy, AJointFoldedPastItsRangeIsImplausible) {
  Pose pose = curled(20);
  pose.flexion[2][2] = 150;
  EXPECT_EQ(assess_anatomy(make_hand(pose)).implausible_joints, 1);
}

TEST(AssessAnatomy, WrongBoneLengthsRaiseTheError) {
  Pose pose = curled(20);
  pose.lengths_scale = {3, 3, 0.3};
  const Anatomy a = assess_anatomy(make_hand(pose));
  EXPECT_GT(a.bone_length_error, assess_anatomy(make_hand(curled(20))).bone_length_error + 0.15);
  EXPECT_LT(a.score, 0.6);
}

TEST(AssessAnatomy, FingersSwappingPlacesAcrossThePalmCount) {
  std::vector<Point3> hand = make_hand(curled(10));
  // Index tip over beyond the ring finger.
  hand[8].x = 0.05;
  EXPECT_GE(assess_anatomy(hand).crossed_fingers, 1);
}

TEST(AssessAnatomy, RejectsAnIncompleteSkeleton) {
  EXPECT_EQ(assess_anatomy(std::vector<Point3>(20)).score, 0.0);
  EXPECT_EQ(assess_anatomy(std::vector<Point3>(21)).score, 0.0);  // all at one point
}

TEST(SkeletonDisagreement, IsTheMeanDistancePerScale) {
  const std::vector<cv::Point2d> a = {{0, 0}, {10, 0}};
  const std::vector<cv::Point2d> b = {{3, 4}, {10, 0}};
  EXPECT_DOUBLE_EQ(skeleton_disagreement(a, b, 10.0), 0.25);
  EXPECT_DOUBLE_EQ(skeleton_disagreement(a, a, 10.0), 0.0);
}

}  // namespace
}  // namespace grasp
