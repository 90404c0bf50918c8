// Tracking on video: the previous frame's landmarks frame the next crop, and the palm search runs
// only when the hand is lost. Clips are made here from the shared photos (test_videos.h).
//
// Environment as hand_landmark_classifier_test.cpp: GRASP_MODELS_DIR (with default/) and
// GRASP_SHARED_DIR (with data/images/); each test skips, saying why, when either is missing.

#include <gtest/gtest.h>

#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "error.h"
#include "hand_landmark_classifier.h"
#include "hand_model_config.h"
#include "shared_photos_test.h"
#include "temp_dir.h"
#include "test_videos.h"

namespace grasp {
namespace {

int runs(const ClassifierOutput& output, const std::string& network) {
  for (const auto& [name, count] : output.network_runs) {
    if (name == network) return count;
  }
  return -1;
}

class HandVideoTest : public test::SharedPhotosTest {
 protected:
  static void SetUpTestSuite() {
    const auto model = test::default_model_dir();
    if (!model) return;
    try {
      classifier_ = std::make_unique<HandLandmarkClassifier>(
          read_hand_model_config(model->string()), 1, 40'000'000);
    } catch (const Error& e) {
      load_error_ = e.what();
    }
  }
  static void TearDownTestSuite() { classifier_.reset(); }
  void SetUp() override { require_model_and_photos(classifier_ != nullptr, load_error_); }

  cv::Mat photo(const std::string& name) {
    const cv::Mat image = cv::imread((images_ / name).string());
    if (image.empty()) ADD_FAILURE() << images_ / name << " is missing";
    return image;
  }

  std::vector<GraspClassifier::Frame> classify(const std::vector<cv::Mat>& frames) {
    const std::string path = dir_.file("clip.avi");
    EXPECT_TRUE(test::write_video(path, frames, 30.0, "MJPG"));
    VideoInput input;
    input.path = path;
    std::vector<GraspClassifier::Frame> out;
    classifier_->classify_video(input, VideoLimits{},
                                [&](GraspClassifier::Frame f) { out.push_back(std::move(f)); });
    return out;
  }

  static std::unique_ptr<HandLandmarkClassifier> classifier_;
  static std::string load_error_;
  test::TempDir dir_;
};

std::unique_ptr<HandLandmarkClassifier> HandVideoTest::classifier_;
std::string HandVideoTest::load_error_;

TEST_F(HandVideoTest, AHandMovingAFewPixelsAFrameIsTrackedWithoutPalmSearches) {
  const auto frames = classify(test::moving_clip(photo("apple_grasp.jpg"), {640, 480}, 15, 3, 1));
  ASSERT_EQ(frames.size(), 15u);
  for (const auto& frame : frames) {
    SCOPED_TRACE("frame " + std::to_string(frame.index));
    ASSERT_TRUE(frame.output.hand.has_value());
    if (frame.index == 0) continue;
    EXPECT_EQ(runs(frame.output, "palm_detector"), 0);
    EXPECT_EQ(runs(frame.output, "landmark_model"), 1);
    EXPECT_NE(frame.output.hand->selection.find("tracked"), std::string::npos);
  }
  // The landmarks follow the photo: 14 frames x 3 px to the right.
  const double moved =
      frames.back().output.hand->landmarks[0].x - frames[0].output.hand->landmarks[0].x;
  EXPECT_NEAR(moved, 42.0, 8.0);
}

TEST_F(HandVideoTest, AHandLostIsSearchedForAgainWhenItReturns) {
  const cv::Mat apple = photo("apple_grasp.jpg");
  std::vector<cv::Mat> clip = test::moving_clip(apple, {640, 480}, 4, 2, 0);
  for (int i = 0; i < 4; ++i) clip.push_back(cv::Mat(480, 640, CV_8UC3, cv::Scalar(128, 128, 128)));
  for (const cv::Mat& frame : test::moving_clip(apple, {640, 480}, 4, 2, 0)) clip.push_back(frame);
  const auto frames = classify(clip);
  ASSERT_EQ(frames.size(), 12u);
  for (std::size_t i = 4; i < 8; ++i) EXPECT_FALSE(frames[i].output.hand) << "frame " << i;
  ASSERT_TRUE(frames[8].output.hand);
  // Back after the grey frames: found by a search, not tracked from a hand that was not there.
  EXPECT_EQ(frames[8].output.hand->selection.find("tracked"), std::string::npos);
  EXPECT_NE(frames[9].output.hand->selection.find("tracked"), std::string::npos);
}

}  // namespace
}  // namespace grasp
