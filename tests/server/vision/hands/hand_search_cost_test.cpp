// What the hand search costs in network runs on the shared photos, and that its two shortcuts
// (the crop look and a palm's single look) answer as the two-look search does.
//
// Environment as hand_landmark_classifier_test.cpp: GRASP_MODELS_DIR (with default/) and
// GRASP_SHARED_DIR (with data/images/); each test skips, saying why, when either is missing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "benchmark_frames.h"
#include "error.h"
#include "hand_landmark_classifier.h"
#include "hand_model_config.h"
#include "hand_plausibility.h"
#include "shared_photos_test.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

// Real hands drift up to this much (per crop side) between two looks: two answers this close
// are the same answer.
constexpr double kSameAnswer = 0.027;

using test::camera_frame;

// The benchmark's hand crop of `image`, around `hand`.
cv::Mat hand_crop_of(const cv::Mat& image, const TrackedHand& hand) {
  return image(test::hand_square(hand.points, image.size())).clone();
}

using test::dihedral_copy;

// How far apart two answers' landmarks are, per side of the reference's final crop.
double distance(const TrackedHand& hand, const TrackedHand& reference) {
  std::vector<cv::Point2d> a, b;
  for (const cv::Point3d& p : hand.points) a.emplace_back(p.x, p.y);
  for (const cv::Point3d& p : reference.points) b.emplace_back(p.x, p.y);
  return skeleton_disagreement(a, b, reference.crop.side);
}

class HandSearchCostTest : public test::SharedPhotosTest {
 protected:
  static void SetUpTestSuite() {
    const auto model = test::default_model_dir();
    if (!model) return;
    try {
      HandModelConfig config = read_hand_model_config(model->string());
      fast_ = std::make_unique<HandLandmarkClassifier>(config, 1, 40'000'000);
      config.tracker.crop_first = false;
      palms_only_ = std::make_unique<HandLandmarkClassifier>(config, 1, 40'000'000);
      config.tracker.single_look = false;
      two_looks_ = std::make_unique<HandLandmarkClassifier>(config, 1, 40'000'000);
    } catch (const Error& e) {
      load_error_ = e.what();
    }
  }
  static void TearDownTestSuite() {
    fast_.reset();
    palms_only_.reset();
    two_looks_.reset();
  }

  void SetUp() override { require_model_and_photos(fast_ != nullptr, load_error_); }

  cv::Mat photo(const std::string& name) {
    const cv::Mat image = cv::imread((images_ / name).string());
    if (image.empty()) ADD_FAILURE() << images_ / name << " is missing";
    return image;
  }

  // The shortcuts' answer agrees with the two-look search's: both find a hand or neither does,
  // and the landmarks are the same answer.
  void expect_same_answer(const cv::Mat& image, const std::string& what) {
    SCOPED_TRACE(what);
    const TrackResult fast = fast_->track(image, std::nullopt);
    const TrackResult reference = two_looks_->track(image, std::nullopt);
    ASSERT_EQ(fast.hands.empty(), reference.hands.empty());
    if (fast.hands.empty()) return;
    EXPECT_LE(distance(fast.hands.front(), reference.hands.front()), kSameAnswer)
        << "found by " << fast.hands.front().found_by;
    EXPECT_LE(fast.palm_forwards, reference.palm_forwards);
  }

  static inline std::unique_ptr<HandLandmarkClassifier> fast_;        // as model.json says
  static inline std::unique_ptr<HandLandmarkClassifier> palms_only_;  // no crop look
  static inline std::unique_ptr<HandLandmarkClassifier> two_looks_;   // neither shortcut
  static inline std::string load_error_;
};

TEST_F(HandSearchCostTest, AHandCropCostsOneLandmarkRunAndNoDetection) {
  // The benchmark's hand crop of its apple_grasp frame; the two-look search costs 1 + 6 on it (the
  // detector's orientation, then 180, then 90 degrees, each looked at twice).
  const cv::Mat frame = camera_frame(photo("apple_grasp.jpg"));
  const TrackResult on_frame = two_looks_->track(frame, std::nullopt);
  ASSERT_FALSE(on_frame.hands.empty());
  const cv::Mat crop = hand_crop_of(frame, on_frame.hands.front());
  const TrackResult found = fast_->track(crop, std::nullopt);
  ASSERT_EQ(found.hands.size(), 1u);
  EXPECT_EQ(found.hands.front().found_by, "crop");
  EXPECT_EQ(found.hands.front().looks, 1);
  EXPECT_EQ(found.palm_forwards, 0);
  EXPECT_EQ(found.landmark_forwards, 1);
  EXPECT_TRUE(found.searched.empty());

  const TrackResult reference = two_looks_->track(crop, std::nullopt);
  ASSERT_FALSE(reference.hands.empty());
  EXPECT_LE(distance(found.hands.front(), reference.hands.front()), kSameAnswer);
  EXPECT_EQ(reference.palm_forwards + reference.landmark_forwards, 7);

  // And the answer says how it was found.
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", crop, png));
  const ClassifierOutput out = fast_->classify(std::string(png.begin(), png.end()), std::nullopt);
  ASSERT_TRUE(out.hand.has_value());
  EXPECT_NE(out.hand->selection.find("as a hand crop, without palm detection"), std::string::npos)
      << out.hand->selection;
  EXPECT_NEAR(out.hand->score, found.hands.front().landmarks.presence, 1e-6);
}

TEST_F(HandSearchCostTest, WholeFramesCostWhatTheirHandsNeed) {
  struct Case {
    const char* name;
    int palms, landmarks;
    const char* found_by;
  };
  // A hand filling the frame: the crop look alone. A small hand (Natalie's, raised beside her
  // face): the crop look fails (hand_flag 0.0004), the detector finds the palm and its first look
  // agrees with the detector's keypoints, so 1 + 2 as before the shortcuts.
  const Case cases[] = {
      {"apple_grasp.jpg", 0, 1, "crop"},
      {"pexels-daria-shevtsova-1578238.jpg", 0, 1, "crop"},
      {"pexels-ricardo-utsumi-1314554.jpg", 0, 1, "crop"},
      {"pexels-natalie-3759656.jpg", 1, 2, "frame"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const TrackResult found = fast_->track(photo(c.name), std::nullopt);
    ASSERT_FALSE(found.hands.empty());
    EXPECT_EQ(found.palm_forwards, c.palms);
    EXPECT_EQ(found.landmark_forwards, c.landmarks);
    EXPECT_EQ(found.hands.front().found_by, c.found_by);
    EXPECT_EQ(found.hands.front().looks, 1);
  }
  const TrackResult frame = fast_->track(camera_frame(photo("apple_grasp.jpg")), std::nullopt);
  EXPECT_EQ(frame.palm_forwards + frame.landmark_forwards, 1);
}

TEST_F(HandSearchCostTest, APalmAgreeingWithItsFirstLookIsLookedAtOnce) {
  // Without the crop look: the detector's orientation is right on the apple_grasp frame and on
  // Natalie's hand, and wrong on apple_grasp.jpg, where the 180-degree turn still wins after two
  // looks at each of the first two candidates (1 + 3: the detector's look is under min_presence).
  const TrackResult frame = palms_only_->track(camera_frame(photo("apple_grasp.jpg")), {});
  ASSERT_FALSE(frame.hands.empty());
  EXPECT_EQ(frame.palm_forwards, 1);
  EXPECT_EQ(frame.landmark_forwards, 1);
  EXPECT_EQ(frame.hands.front().looks, 1);
  const TrackResult apple = palms_only_->track(photo("apple_grasp.jpg"), std::nullopt);
  ASSERT_FALSE(apple.hands.empty());
  EXPECT_EQ(apple.hands.front().turn_degrees, 180.0);
  EXPECT_EQ(apple.hands.front().looks, 2);
  EXPECT_EQ(apple.palm_forwards, 1);
  EXPECT_EQ(apple.landmark_forwards, 3);
}

TEST_F(HandSearchCostTest, HandFreePhotosFallBackToTheWholeSearch) {
  // The failed crop look costs one landmark run; the search after it is the one without it.
  for (const char* name : {"cat.bmp", "parrot.jpg"}) {
    SCOPED_TRACE(name);
    const cv::Mat image = photo(name);
    const TrackResult fast = fast_->track(image, std::nullopt);
    const TrackResult without = palms_only_->track(image, std::nullopt);
    EXPECT_TRUE(fast.hands.empty());
    EXPECT_TRUE(fast.crop_looked);
    EXPECT_EQ(fast.palm_forwards, 6);  // the frame, its centre and 4 tiles
    EXPECT_EQ(fast.searched, without.searched);
    EXPECT_EQ(fast.landmark_forwards, without.landmark_forwards + 1);
  }
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", photo("cat.bmp"), png));
  const ClassifierOutput out = fast_->classify(std::string(png.begin(), png.end()), std::nullopt);
  ASSERT_TRUE(out.note.has_value());
  EXPECT_EQ(out.note->rfind("no hand found (the landmark model saw none in the image as a whole; "
                            "searched: frame, centre, tile 1",
                            0),
            0u)
      << *out.note;
}

TEST_F(HandSearchCostTest, TurnedAndMirroredCopiesGetTheTwoLookAnswer) {
  // Most of what the shortcuts' thresholds were measured on: the photos with a hand, the
  // benchmark's frame, and the hand crop of each, in all 8 orientations. The crop look declines
  // turned hands (the landmark model wants them upright) and the crop of apple_grasp.jpg, which
  // cuts off the wrist (the detector finds no palm in it either); what answers agrees with the
  // two-look search.
  const cv::Mat apple = photo("apple_grasp.jpg");
  const std::vector<std::pair<std::string, cv::Mat>> photos = {
      {"apple_grasp.jpg", apple},
      {"apple_grasp frame", camera_frame(apple)},
      {"pexels-natalie-3759656.jpg", photo("pexels-natalie-3759656.jpg")},
      {"pexels-ricardo-utsumi-1314554.jpg", photo("pexels-ricardo-utsumi-1314554.jpg")},
  };
  std::vector<std::pair<std::string, cv::Mat>> images;
  for (const auto& [name, image] : photos) {
    images.emplace_back(name, image);
    const TrackResult found = two_looks_->track(image, std::nullopt);
    ASSERT_FALSE(found.hands.empty()) << name;
    images.emplace_back(name + "'s hand crop", hand_crop_of(image, found.hands.front()));
  }
  const char* copies[] = {"",          " turned 90",   " turned 180",   " turned 270",
                          " mirrored", " mirrored 90", " mirrored 180", " mirrored 270"};
  for (const auto& [name, image] : images) {
    for (int v = 0; v < 8; ++v) expect_same_answer(dihedral_copy(image, v), name + copies[v]);
  }
}

}  // namespace
}  // namespace grasp
