#include <gtest/gtest.h>

#include "hand_landmark_classifier.h"

namespace grasp {
namespace {

TrackedHand tracked(double right_score) {
  TrackedHand hand;
  for (int i = 0; i < 21; ++i) hand.points.emplace_back(100 + i, 200 - 2 * i, 0.5 * i);
  hand.landmarks.world.assign(21, Point3{0.01, 0.02, 0.03});
  hand.landmarks.right_score = right_score;
  hand.palm.score = 0.87;
  hand.found_by = "frame";
  hand.quality = 0.65;
  return hand;
}

TEST(Observe, ReportsTheHandInImagePixels) {
  const HandObservation o = observe(tracked(0.9), 1);
  ASSERT_EQ(o.landmarks.size(), 21u);
  EXPECT_DOUBLE_EQ(o.landmarks[20].x, 120);
  EXPECT_DOUBLE_EQ(o.landmarks[20].y, 160);
  EXPECT_DOUBLE_EQ(o.landmarks[20].z, 10);
  EXPECT_DOUBLE_EQ(o.box.x, 100);
  EXPECT_DOUBLE_EQ(o.box.y, 160);
  EXPECT_DOUBLE_EQ(o.box.width, 20);
  EXPECT_DOUBLE_EQ(o.box.height, 40);
  EXPECT_DOUBLE_EQ(o.score, 0.87);
  EXPECT_EQ(o.world_landmarks.size(), 21u);
  EXPECT_EQ(o.hands_found, 1);
}

TEST(Observe, ReadsHandednessAsTheModelsRightScore) {
  EXPECT_EQ(observe(tracked(0.9), 1).handedness, "right");
  EXPECT_DOUBLE_EQ(observe(tracked(0.9), 1).handedness_score, 0.9);
  EXPECT_EQ(observe(tracked(0.2), 1).handedness, "left");
  EXPECT_DOUBLE_EQ(observe(tracked(0.2), 1).handedness_score, 0.8);
}

TEST(Observe, SaysWhyThisHandWasChosen) {
  EXPECT_EQ(observe(tracked(0.9), 1).selection.rfind("the only hand", 0), 0u);
  TrackedHand turned = tracked(0.9);
  turned.turn_degrees = 180;
  const std::string selection = observe(turned, 2).selection;
  EXPECT_EQ(selection.rfind("the likeliest of 2 hands", 0), 0u) << selection;
  EXPECT_NE(selection.find("turned 180 degrees"), std::string::npos) << selection;
}

TEST(RankHands, TheSurestAndNearestHandComesFirst) {
  std::vector<TrackedHand> hands(3);
  hands[0].quality = 0.9;  // sure, but far: 0.9 x 60
  hands[0].crop.side = 60;
  hands[1].quality = 0.5;  // near, unsure: 0.5 x 200
  hands[1].crop.side = 200;
  hands[2].quality = 0.8;  // sure and near: 0.8 x 150
  hands[2].crop.side = 150;
  EXPECT_EQ(rank_hands(hands), (std::vector<std::size_t>{2, 1, 0}));
  EXPECT_TRUE(rank_hands({}).empty());
}

TEST(Observe, SaysWhenNoDetectorRanOrOneLookSufficed) {
  TrackedHand crop = tracked(0.9);
  crop.found_by = "roi crop";
  crop.looks = 1;
  const std::string by_crop = observe(crop, 1).selection;
  EXPECT_NE(by_crop.find("found by the roi seen whole as a hand crop, without palm detection"),
            std::string::npos)
      << by_crop;
  TrackedHand agreed = tracked(0.9);
  agreed.looks = 1;
  const std::string by_palm = observe(agreed, 1).selection;
  EXPECT_NE(by_palm.find("found by the frame search, one look agreeing with the detector's"),
            std::string::npos)
      << by_palm;
  EXPECT_EQ(observe(tracked(0.9), 1).selection.find("one look"), std::string::npos);
}

}  // namespace
}  // namespace grasp
