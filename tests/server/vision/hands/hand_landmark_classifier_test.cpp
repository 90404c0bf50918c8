// The MediaPipe hand classifier on the shared photos, loaded as the server loads it.
//
// Environment: GRASP_MODELS_DIR (the directory tools/prepare_default_model.sh fills; the model
// is its default/) and GRASP_SHARED_DIR (with data/images/). Skips, saying why, when either is
// missing. The pixel regions below were picked by drawing the landmarks onto each photo.

#include "hand_landmark_classifier.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "error.h"
#include "expect_error.h"
#include "hand_model_config.h"
#include "model_loader.h"
#include "shared_photos_test.h"
#include "test_images.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

using test::directory_from_env;

std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::stringstream bytes;
  bytes << file.rdbuf();
  return bytes.str();
}

struct Region {
  double left, top, right, bottom;
};

::testing::AssertionResult landmark_in(const ClassifierOutput& out, int index, Region r) {
  if (!out.hand) return ::testing::AssertionFailure() << "no hand";
  const Point3& p = out.hand->landmarks.at(static_cast<std::size_t>(index));
  if (p.x >= r.left && p.x <= r.right && p.y >= r.top && p.y <= r.bottom) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "landmark " << index << " at (" << p.x << ", " << p.y << ") lies outside x " << r.left
         << ".." << r.right << ", y " << r.top << ".." << r.bottom;
}

double mass(const ClassifierOutput& out, const ModelInfo& info,
            const std::vector<std::string>& labels) {
  double sum = 0.0;
  for (std::size_t i = 0; i < info.labels.size(); ++i) {
    for (const std::string& label : labels) {
      if (info.labels[i] == label) sum += out.probabilities[i];
    }
  }
  return sum;
}

class HandModelTest : public test::SharedPhotosTest {
 protected:
  static void SetUpTestSuite() {
    const auto model = test::default_model_dir();
    if (!model) return;
    try {
      classifier_ = load_model(model->string(), ModelLoadOptions{});
    } catch (const Error& e) {
      load_error_ = e.what();
    }
  }
  static void TearDownTestSuite() { classifier_.reset(); }

  void SetUp() override { require_model_and_photos(classifier_ != nullptr, load_error_); }

  std::string photo(const std::string& name) {
    const fs::path path = images_ / name;
    if (!fs::exists(path)) ADD_FAILURE() << path << " is missing";
    return read_file(path);
  }

  ClassifierOutput classify(const std::string& name, std::optional<Roi> roi = std::nullopt) {
    return classifier_->classify(photo(name), roi);
  }

  static inline std::shared_ptr<const GraspClassifier> classifier_;
  static inline std::string load_error_;
};

TEST_F(HandModelTest, DescribesItself) {
  const ModelInfo& info = classifier_->info();
  EXPECT_EQ(info.kind, "mediapipe_hands");
  EXPECT_EQ(info.name, "mediapipe-hands-grasp");
  EXPECT_EQ(info.licence, "Apache-2.0 (MediaPipe Hands models)");
  EXPECT_GE(info.labels.size(), 2u);
  EXPECT_EQ(info.prior.size(), info.labels.size());
  bool lists_palm_detector = false;
  for (const auto& [key, value] : info.details) {
    if (key == "palm_detector" && value == "palm_detection_full.onnx") lists_palm_detector = true;
  }
  EXPECT_TRUE(lists_palm_detector);
}

TEST_F(HandModelTest, AppleGraspLandmarksLieOnTheFingers) {
  const ClassifierOutput out = classify("apple_grasp.jpg");
  ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
  EXPECT_FALSE(out.note.has_value());
  EXPECT_EQ(out.hand->landmarks.size(), 21u);
  EXPECT_EQ(out.hand->world_landmarks.size(), 21u);
  EXPECT_EQ(out.hand->hands_found, 1);
  EXPECT_GT(out.hand->score, 0.5);
  // The wrist at the lower right, where the forearm leaves the frame; the detector's own
  // orientation puts it on the back of the hand, near (325, 300).
  EXPECT_TRUE(landmark_in(out, 0, {300, 430, 420, 540}));
  // The knuckles along the right edge of the hand.
  for (int mcp : {5, 9, 13, 17}) EXPECT_TRUE(landmark_in(out, mcp, {280, 170, 440, 300}));
  // The index finger over the top of the apple, its tip at the apple's upper left.
  EXPECT_TRUE(landmark_in(out, 6, {200, 30, 300, 120}));
  EXPECT_TRUE(landmark_in(out, 8, {60, 40, 200, 150}));
  // The thumb down the apple's left side.
  EXPECT_TRUE(landmark_in(out, 4, {0, 200, 80, 310}));
  EXPECT_EQ(out.hand->handedness, "right");  // the back of a right hand, thumb on the left
  // A learned head's features: the grasp head's, the 63 world coordinates, and the landmark
  // model's 1152 pooled features of the final crop and its last block (192 channels at 7x7)
  // pooled whole and by quadrant, read from the same run.
  EXPECT_EQ(classifier_->info().feature_dimensions, 39u + 63u + 1152u + 5u * 192u);
  ASSERT_EQ(out.features.size(), classifier_->info().feature_dimensions);
  const auto world = out.features.begin() + 39;
  EXPECT_FLOAT_EQ(world[3 * 8 + 1], static_cast<float>(out.hand->world_landmarks[8].y));
  const auto embedding = world + 63;
  EXPECT_TRUE(std::any_of(embedding, out.features.end(), [](float v) { return v > 0.0f; }));
  EXPECT_TRUE(std::all_of(embedding, out.features.end(), [](float v) { return std::isfinite(v); }));
}

// Frames of aist-hand seen from a few metres (the hand 50-120 px): each gave no hand while a
// palm found wanting in one search area was skipped in every later one. Looked at again, zoomed
// in or framed otherwise, the detector's box gives a crop that shows the hand.
TEST_F(HandModelTest, APalmFoundWantingOnceIsLookedAtAgainWhereItIsFoundAgain) {
  const fs::path aist = images_.parent_path() / "grasps" / "aist-hand" / "images";
  if (!fs::exists(aist / "large_diameter__334.jpg")) {
    GTEST_SKIP() << "skipped: needs " << aist << " (../shared's aist-hand photos)";
  }
  for (const char* name :
       {"large_diameter__334.jpg", "parallel_extension__210.jpg", "precision_sphere__81.jpg"}) {
    SCOPED_TRACE(name);
    const ClassifierOutput out = classifier_->classify(read_file(aist / name), std::nullopt);
    ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
    EXPECT_GT(out.hand->box.width, 40.0);
    EXPECT_LT(out.hand->box.width, 140.0);
  }
}

TEST_F(HandModelTest, MirroredAppleGraspIsFoundThroughTheTurnedCrop) {
  // Mirrored, the detector's crop gets hand_flag 0.60 (the original's 0.49 is under the bar), so
  // the drift between its two looks and its anatomy (either suffices) must reject it. The palm
  // search alone: the crop look, which sees this hand upright already, would answer first.
  HandModelConfig config = read_hand_model_config(test::default_model_dir()->string());
  config.tracker.crop_first = false;
  const HandLandmarkClassifier palm_search(config, 1, 40'000'000);
  const std::string bytes = photo("apple_grasp.jpg");
  cv::Mat image = cv::imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())),
      cv::IMREAD_COLOR);
  ASSERT_EQ(image.cols, 477);
  cv::flip(image, image, 1);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", image, png));
  const ClassifierOutput out =
      palm_search.classify(std::string(png.begin(), png.end()), std::nullopt);
  ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
  EXPECT_NE(out.hand->selection.find("turned 180 degrees"), std::string::npos)
      << out.hand->selection;
  EXPECT_TRUE(landmark_in(out, 0, {477 - 420, 430, 477 - 300, 540}));
  EXPECT_TRUE(landmark_in(out, 8, {477 - 200, 40, 477 - 60, 150}));
  EXPECT_EQ(out.hand->handedness, "left");
}

// What training learns from besides the photo: the features the whole search gives on the photo
// mirrored, the same as for a mirrored copy of the file, and not the photo's own.
TEST_F(HandModelTest, MirroredFeaturesAreThoseOfTheMirroredPhoto) {
  const std::string bytes = photo("apple_grasp.jpg");
  cv::Mat image = cv::imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())),
      cv::IMREAD_COLOR);
  cv::flip(image, image, 1);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", image, png));
  const ClassifierOutput flipped =
      classifier_->classify(std::string(png.begin(), png.end()), std::nullopt);
  ASSERT_TRUE(flipped.hand.has_value()) << flipped.note.value_or("");
  const std::vector<float> mirrored = classifier_->mirrored_features(bytes);
  ASSERT_EQ(mirrored.size(), classifier_->info().feature_dimensions);
  EXPECT_EQ(mirrored, flipped.features);
  EXPECT_NE(mirrored, classify("apple_grasp.jpg").features);
  EXPECT_GRASP_ERROR(classifier_->mirrored_features("text"), ErrorCode::kUnsupportedMedia, "");
}

TEST_F(HandModelTest, AppleGraspFavoursSphereGraspsOverCylinderWraps) {
  const ClassifierOutput out = classify("apple_grasp.jpg");
  ASSERT_TRUE(out.hand.has_value());
  const ModelInfo& info = classifier_->info();
  const std::vector<std::string> spheres = {"power_sphere", "sphere_4_finger", "sphere_3_finger",
                                            "precision_sphere"};
  const std::vector<std::string> cylinders = {"large_diameter", "small_diameter", "medium_wrap"};
  EXPECT_GT(mass(out, info, spheres), mass(out, info, cylinders))
      << "the grasp head reads the apple grasp as a cylinder wrap";
}

TEST_F(HandModelTest, PhotosWithoutHandsAnswerWithThePrior) {
  for (const char* name : {"cat.bmp", "parrot.jpg"}) {
    SCOPED_TRACE(name);
    const ClassifierOutput out = classify(name);
    EXPECT_FALSE(out.hand.has_value());
    ASSERT_TRUE(out.note.has_value());
    EXPECT_EQ(out.note->rfind("no hand found", 0), 0u) << *out.note;
    EXPECT_EQ(out.probabilities, classifier_->info().prior);
    EXPECT_TRUE(out.features.empty());
  }
}

TEST_F(HandModelTest, PexelsPhotosFindTheirHands) {
  {
    // The back of a left hand, fingers spread up.
    const ClassifierOutput out = classify("pexels-daria-shevtsova-1578238.jpg");
    ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
    EXPECT_TRUE(landmark_in(out, 0, {300, 750, 420, 860}));
    EXPECT_TRUE(landmark_in(out, 12, {560, 140, 650, 230}));
    EXPECT_TRUE(landmark_in(out, 4, {720, 540, 800, 620}));
    EXPECT_EQ(out.hand->handedness, "left");
  }
  {
    // A small raised left hand, palm to the camera, at the upper right of a portrait.
    const ClassifierOutput out = classify("pexels-natalie-3759656.jpg");
    ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
    for (int i = 0; i < 21; ++i) EXPECT_TRUE(landmark_in(out, i, {760, 150, 940, 460}));
    EXPECT_EQ(out.hand->handedness, "left");
  }
  {
    // A right palm filling the frame; its handedness score (0.58) is too close to call.
    const ClassifierOutput out = classify("pexels-ricardo-utsumi-1314554.jpg");
    ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
    EXPECT_TRUE(landmark_in(out, 0, {370, 840, 480, 940}));
    EXPECT_TRUE(landmark_in(out, 12, {470, 210, 560, 300}));
    EXPECT_TRUE(landmark_in(out, 20, {120, 300, 200, 390}));
  }
}

TEST_F(HandModelTest, RoiNarrowsTheSearch) {
  const ClassifierOutput on_hand = classify("pexels-natalie-3759656.jpg", Roi{700, 100, 300, 400});
  ASSERT_TRUE(on_hand.hand.has_value()) << on_hand.note.value_or("");
  EXPECT_NE(on_hand.hand->selection.find("roi"), std::string::npos) << on_hand.hand->selection;
  EXPECT_TRUE(landmark_in(on_hand, 9, {800, 260, 900, 340}));
  // Her face and hair: the hand outside the roi is not looked for.
  const ClassifierOutput elsewhere =
      classify("pexels-natalie-3759656.jpg", Roi{100, 100, 500, 500});
  EXPECT_FALSE(elsewhere.hand.has_value());
  ASSERT_TRUE(elsewhere.note.has_value());
  EXPECT_NE(elsewhere.note->find("roi"), std::string::npos) << *elsewhere.note;
}

// A region drawn tightly around the hand, as a person draws one: the hand fills it edge to edge,
// which leaves the networks no context, so the region twice as large is looked at next.
TEST_F(HandModelTest, ARegionDrawnTightlyAroundTheHandStillFindsIt) {
  const ClassifierOutput whole = classify("apple_grasp.jpg");
  ASSERT_TRUE(whole.hand.has_value());
  const auto& box = whole.hand->box;
  const Roi tight{static_cast<int>(box.x), static_cast<int>(box.y), static_cast<int>(box.width),
                  static_cast<int>(box.height)};
  const ClassifierOutput drawn = classify("apple_grasp.jpg", tight);
  ASSERT_TRUE(drawn.hand.has_value()) << (drawn.note ? *drawn.note : "");
  EXPECT_NE(drawn.hand->selection.find("roi with margin"), std::string::npos)
      << drawn.hand->selection;
  // The same hand: its box within a few pixels of the whole image's.
  EXPECT_NEAR(drawn.hand->box.x, box.x, 8.0);
  EXPECT_NEAR(drawn.hand->box.width, box.width, 12.0);
}

TEST_F(HandModelTest, OfTwoHandsClassifiesTheLikeliestAndReportsTheOther) {
  // Daria's hand (large, left half) beside Natalie's (small, right half), each photo at 512x512.
  cv::Mat halves[2];
  const char* names[2] = {"pexels-daria-shevtsova-1578238.jpg", "pexels-natalie-3759656.jpg"};
  for (int i = 0; i < 2; ++i) {
    const std::string bytes = photo(names[i]);
    const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8U,
                          const_cast<char*>(bytes.data()));
    cv::resize(cv::imdecode(encoded, cv::IMREAD_COLOR), halves[i], {512, 512}, 0, 0,
               cv::INTER_AREA);
  }
  cv::Mat both;
  cv::hconcat(halves[0], halves[1], both);
  std::vector<uchar> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", both, jpeg));
  const ClassifierOutput out =
      classifier_->classify(std::string(jpeg.begin(), jpeg.end()), std::nullopt);
  ASSERT_TRUE(out.hand.has_value()) << out.note.value_or("");
  EXPECT_EQ(out.hand->hands_found, 2);
  EXPECT_EQ(out.hand->selection.rfind("the likeliest of 2 hands", 0), 0u) << out.hand->selection;
  EXPECT_LT(out.hand->box.x + out.hand->box.width, 512) << "classified the smaller hand";
  // The other hand is there too, classified on its own.
  ASSERT_EQ(out.other_hands.size(), 1u);
  EXPECT_GT(out.other_hands[0].hand.box.x, 512);
  EXPECT_EQ(out.other_hands[0].probabilities.size(), out.probabilities.size());
  EXPECT_FALSE(out.other_hands[0].features.empty());
  EXPECT_EQ(out.other_hands[0].hand.selection.rfind("not chosen: ranked 2 of 2", 0), 0u);
}

TEST_F(HandModelTest, ConcurrentRequestsGetTheSameAnswer) {
  ModelLoadOptions options;
  options.instances = 2;
  const auto shared = load_model(test::default_model_dir()->string(), options);
  const std::string apple = photo("apple_grasp.jpg");
  const ClassifierOutput alone = shared->classify(apple, std::nullopt);
  ASSERT_TRUE(alone.hand.has_value());
  std::vector<ClassifierOutput> outs(4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < outs.size(); ++i) {
    threads.emplace_back([&, i] { outs[i] = shared->classify(apple, std::nullopt); });
  }
  for (std::thread& t : threads) t.join();
  for (const ClassifierOutput& out : outs) {
    ASSERT_TRUE(out.hand.has_value());
    for (std::size_t i = 0; i < 21; ++i) {
      EXPECT_NEAR(out.hand->landmarks[i].x, alone.hand->landmarks[i].x, 1e-3) << i;
      EXPECT_NEAR(out.hand->landmarks[i].y, alone.hand->landmarks[i].y, 1e-3) << i;
    }
    EXPECT_EQ(out.probabilities.size(), alone.probabilities.size());
  }
}

int runs_of(const ClassifierOutput& out, const std::string& network) {
  for (const auto& [name, count] : out.network_runs) {
    if (name == network) return count;
  }
  return -1;
}

// OpenCV's warps address pixels with 16-bit coordinates, so remap() asserted on this image and
// the client got 500 with OpenCV's assertion text.
TEST_F(HandModelTest, AnImage32767PixelsWideIsTooLargeNotAnOpenCvAssertion) {
  const std::string wide = test::encode(test::solid(32767, 2, test::kRed), ".png");
  try {
    classifier_->classify(wide, std::nullopt);
    ADD_FAILURE() << "a 32767-pixel side was classified";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kTooLarge) << e.what();
    EXPECT_NE(std::string(e.what()).find("32767"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("OpenCV("), std::string::npos) << e.what();
  }
  // One pixel less is read and searched like any image.
  const std::string narrower = test::encode(test::solid(32766, 2, test::kRed), ".png");
  EXPECT_FALSE(classifier_->classify(narrower, std::nullopt).hand.has_value());
}

// A pixel-thin image is read and searched like any other: no hand, not an OpenCV assertion.
TEST_F(HandModelTest, APixelThinImageFindsNoHandRatherThanFailing) {
  for (const auto& [width, height] : {std::pair{1000, 1}, std::pair{1, 1000}}) {
    const std::string thin = test::encode(test::solid(width, height, test::kRed), ".png");
    EXPECT_FALSE(classifier_->classify(thin, std::nullopt).hand.has_value()) << width;
  }
}

TEST_F(HandModelTest, DeclaresAnImagesSizeFromItsHeaderForTheRequestsPixelLimit) {
  const auto size = classifier_->declared_size(test::png_declaring(6300, 4000));
  ASSERT_TRUE(size.has_value());
  EXPECT_EQ(size->width, 6300);
  EXPECT_EQ(size->height, 4000);
  EXPECT_EQ(classifier_->max_pixels(), ModelLoadOptions{}.max_pixels);
}

TEST_F(HandModelTest, ReportsItsStages) {
  const std::string bytes = photo("apple_grasp.jpg");
  const auto started = std::chrono::steady_clock::now();
  const ClassifierOutput out = classifier_->classify(bytes, std::nullopt);
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  std::vector<std::string> stages;
  std::map<std::string, double> ms_of;
  double sum_ms = 0.0;
  for (const auto& [stage, ms] : out.timings) {
    stages.push_back(stage);
    ms_of[stage] = ms;
    sum_ms += ms;
    EXPECT_GE(ms, 0.0) << stage;
  }
  EXPECT_EQ(stages,
            (std::vector<std::string>{"decode", "preprocess", "detect", "landmarks", "head"}));
  // Every landmark run has its crop cut first, and that time is counted once: in preprocess,
  // not again in landmarks (the stages cover the whole call, so a time counted twice would
  // take their sum past the call's wall time).
  ASSERT_GT(runs_of(out, "landmark_model"), 0);
  EXPECT_GT(ms_of["preprocess"], 0.0);
  EXPECT_GT(ms_of["landmarks"], 0.0);
  EXPECT_LE(sum_ms, wall_ms);
}

TEST_F(HandModelTest, ReportsItsNetworkRuns) {
  // Found in the whole image: one detection at most (none if the landmark model is shown the
  // image first), and a landmark run for each look at the hand.
  const ClassifierOutput found = classify("apple_grasp.jpg");
  ASSERT_TRUE(found.hand.has_value());
  EXPECT_GE(runs_of(found, "palm_detector"), 0);
  EXPECT_LE(runs_of(found, "palm_detector"), 1);
  EXPECT_GE(runs_of(found, "landmark_model"), 1);
  // No hand: one detection per area the note says was searched.
  const ClassifierOutput none = classify("parrot.jpg");
  ASSERT_TRUE(none.note.has_value());
  const std::size_t areas =
      1 + static_cast<std::size_t>(std::count(none.note->begin(), none.note->end(), ','));
  EXPECT_EQ(runs_of(none, "palm_detector"), static_cast<int>(areas)) << *none.note;
  EXPECT_GE(runs_of(none, "landmark_model"), 0);
}

}  // namespace
}  // namespace grasp
