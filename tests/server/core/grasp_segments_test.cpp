#include "grasp_segments.h"

#include <gtest/gtest.h>

#include "error.h"

namespace grasp {
namespace {

FrameEvidence seen(double time, Probabilities fused, std::string object = "cup") {
  return {time, true, std::move(fused), std::move(object)};
}
FrameEvidence absent(double time) { return {time, false, {}, "cup"}; }

TEST(DecodeSegments, NoFramesNoSegments) { EXPECT_TRUE(decode_segments({}, 2).empty()); }

TEST(DecodeSegments, FramesWithoutAHandGiveNoSegment) {
  EXPECT_TRUE(decode_segments({absent(0.0), absent(0.1), absent(0.2)}, 2).empty());
}

TEST(DecodeSegments, OneSteadyGraspIsOneSegmentWithItsTimesAndMean) {
  const auto segments =
      decode_segments({seen(0.0, {0.8, 0.2}), seen(0.5, {0.6, 0.4}), seen(1.0, {0.7, 0.3})}, 2);
  ASSERT_EQ(segments.size(), 1u);
  EXPECT_EQ(segments[0].grasp, 0u);
  EXPECT_EQ(segments[0].first, 0u);
  EXPECT_EQ(segments[0].last, 2u);
  EXPECT_DOUBLE_EQ(segments[0].start, 0.0);
  EXPECT_DOUBLE_EQ(segments[0].end, 1.5);  // the last frame spans one step
  EXPECT_NEAR(segments[0].mean_probability, 0.7, 1e-12);
  EXPECT_EQ(segments[0].object, "cup");
}

TEST(DecodeSegments, ALoneDisagreeingFrameDoesNotSplitASegment) {
  std::vector<FrameEvidence> frames;
  for (int i = 0; i < 9; ++i) frames.push_back(seen(i, {0.9, 0.1}));
  frames[4].fused = {0.2, 0.8};  // log(0.8 / 0.1) = 2.1 nats < 2 x 4 to switch in and out
  const auto segments = decode_segments(frames, 2);
  ASSERT_EQ(segments.size(), 1u);
  EXPECT_EQ(segments[0].grasp, 0u);
}

TEST(DecodeSegments, ASustainedChangeSplitsWhereItHappens) {
  std::vector<FrameEvidence> frames;
  for (int i = 0; i < 12; ++i)
    frames.push_back(seen(i, i < 7 ? Probabilities{0.9, 0.1} : Probabilities{0.1, 0.9}));
  const auto segments = decode_segments(frames, 2);
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_EQ(segments[0].grasp, 0u);
  EXPECT_EQ(segments[0].last, 6u);
  EXPECT_DOUBLE_EQ(segments[0].end, 7.0);
  EXPECT_EQ(segments[1].grasp, 1u);
  EXPECT_EQ(segments[1].first, 7u);
}

TEST(DecodeSegments, AHandLeavingEndsTheSegmentAndARegraspStartsAnother) {
  std::vector<FrameEvidence> frames;
  for (int i = 0; i < 5; ++i) frames.push_back(seen(i, {0.3, 0.7}));
  for (int i = 5; i < 10; ++i) frames.push_back(absent(i));
  for (int i = 10; i < 15; ++i) frames.push_back(seen(i, {0.3, 0.7}, "bottle"));
  const auto segments = decode_segments(frames, 2);
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_EQ(segments[0].last, 4u);
  EXPECT_EQ(segments[1].first, 10u);
  EXPECT_EQ(segments[1].object, "bottle");
}

TEST(DecodeSegments, AHigherSwitchCostKeepsAShortChangeInside) {
  std::vector<FrameEvidence> frames;
  for (int i = 0; i < 10; ++i)
    frames.push_back(seen(i, i >= 4 && i < 7 ? Probabilities{0.1, 0.9} : Probabilities{0.9, 0.1}));
  EXPECT_EQ(decode_segments(frames, 2, {1.0}).size(), 3u);
  EXPECT_EQ(decode_segments(frames, 2, {10.0}).size(), 1u);
}

TEST(DecodeSegments, ADistributionOfTheWrongSizeIsAnInternalError) {
  EXPECT_THROW(decode_segments({seen(0.0, {1.0})}, 2), Error);
}

}  // namespace
}  // namespace grasp
