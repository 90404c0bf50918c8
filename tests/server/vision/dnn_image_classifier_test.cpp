// The OpenCV classifier on the tiny colour network of tools/make_test_model.py, whose output
// can be computed by hand: logits = 4 · mean RGB of the 32x32 input, plus 1 on the 4th label.
#include "dnn_image_classifier.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "expect_error.h"
#include "model_loader.h"
#include "model_metadata.h"
#include "temp_dir.h"
#include "test_images.h"
#include "test_paths.h"

namespace grasp {
namespace {

using test::encode;
using test::solid;

constexpr std::size_t kLimit = 40'000'000;

Probabilities softmax(const std::vector<double>& logits) {
  Probabilities p;
  double sum = 0.0;
  for (double v : logits) sum += std::exp(v);
  for (double v : logits) p.push_back(std::exp(v) / sum);
  return p;
}

// What the colour network answers for a solid colour with RGB components in [0, 1].
Probabilities expected_for(double r, double g, double b) {
  return softmax({4 * r, 4 * g, 4 * b, 1});
}

void expect_near_all(const Probabilities& actual, const Probabilities& expected,
                     double tol = 1e-5) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(actual[i], expected[i], tol) << i;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// A copy of the colour model whose model.json is changed by `edit`.
void copy_model_with(const test::TempDir& dir,
                     const std::function<std::string(std::string)>& edit) {
  std::filesystem::copy_file(test::colour_model_dir() + "/model.onnx", dir.file("model.onnx"));
  std::ofstream(dir.file("model.json")) << edit(read(test::colour_model_dir() + "/model.json"));
}

class DnnImageClassifierTest : public ::testing::Test {
 protected:
  void SetUp() override { GRASP_REQUIRE_MODEL(test::colour_model_dir()); }

  std::unique_ptr<DnnImageClassifier> load(const std::string& dir, std::size_t instances = 1) {
    return std::make_unique<DnnImageClassifier>(read_model_metadata(dir), instances, kLimit);
  }
};

TEST_F(DnnImageClassifierTest, DescribesTheModel) {
  const auto model = load(test::colour_model_dir());
  const ModelInfo& info = model->info();
  EXPECT_EQ(info.name, "colour-test-model");
  EXPECT_EQ(info.kind, "image_cnn");
  EXPECT_EQ(info.labels, (std::vector<std::string>{"medium_wrap", "power_sphere", "lateral_tripod",
                                                   "prismatic_2_finger"}));
  expect_near_all(info.prior, {0.25, 0.25, 0.25, 0.25}, 0.0);
  const auto detail = [&](const std::string& key) {
    for (const auto& [k, v] : info.details) {
      if (k == key) return v;
    }
    return std::string();
  };
  EXPECT_EQ(detail("input"), "32x32 RGB");
  EXPECT_EQ(detail("output"), "logits");
}

TEST_F(DnnImageClassifierTest, SolidColoursGiveTheHandComputedProbabilities) {
  const auto model = load(test::colour_model_dir());
  const struct {
    cv::Scalar bgr;
    Probabilities expected;
  } cases[] = {
      {test::kRed, expected_for(1, 0, 0)},
      {test::kGreen, expected_for(0, 1, 0)},
      {test::kBlue, expected_for(0, 0, 1)},
      {cv::Scalar(0, 0, 0), expected_for(0, 0, 0)},
      {cv::Scalar(51, 102, 204), expected_for(0.8, 0.4, 0.2)},
  };
  for (const auto& c : cases) {
    const ClassifierOutput out =
        model->classify(encode(solid(64, 48, c.bgr), ".png"), std::nullopt);
    expect_near_all(out.probabilities, c.expected);
    EXPECT_FALSE(out.hand);
    ASSERT_EQ(out.timings.size(), 3u);
    EXPECT_EQ(out.timings[0].first, "decode");
  }
  // softmax(4, 0, 0, 1): red is medium_wrap at e^4 / (e^4 + e + 2).
  const auto red = model->classify(encode(solid(8, 8, test::kRed), ".png"), std::nullopt);
  EXPECT_NEAR(red.probabilities[0], std::exp(4.0) / (std::exp(4.0) + std::exp(1.0) + 2), 1e-5);
}

TEST_F(DnnImageClassifierTest, TheRoiChoosesWhatTheNetworkSees) {
  const auto model = load(test::colour_model_dir());
  cv::Mat image = solid(64, 32, test::kRed);
  image(cv::Rect(32, 0, 32, 32)).setTo(test::kBlue);
  const std::string png = encode(image, ".png");
  expect_near_all(model->classify(png, Roi{32, 0, 32, 32}).probabilities, expected_for(0, 0, 1));
  expect_near_all(model->classify(png, Roi{0, 0, 32, 32}).probabilities, expected_for(1, 0, 0));
  expect_near_all(model->classify(png, std::nullopt).probabilities, expected_for(0.5, 0, 0.5),
                  1e-3);
  EXPECT_GRASP_ERROR(model->classify(png, Roi{100, 100, 10, 10}), ErrorCode::kInvalidInput,
                     "outside the 64x32 image");
}

TEST_F(DnnImageClassifierTest, AProbabilitiesModelGivesTheSameAnswer) {
  GRASP_REQUIRE_MODEL(test::softmax_model_dir());
  const auto logits = load(test::colour_model_dir());
  const auto probabilities = load(test::softmax_model_dir());
  EXPECT_FALSE(read_model_metadata(test::softmax_model_dir()).outputs_logits);
  const std::string png = encode(solid(16, 16, cv::Scalar(51, 102, 204)), ".png");
  expect_near_all(probabilities->classify(png, std::nullopt).probabilities,
                  logits->classify(png, std::nullopt).probabilities);
  expect_near_all(probabilities->classify(png, std::nullopt).probabilities,
                  expected_for(0.8, 0.4, 0.2));
}

TEST_F(DnnImageClassifierTest, ReadingAProbabilityNetworkAsLogitsChangesTheAnswer) {
  // The "output" field matters: softmax applied twice flattens the distribution.
  GRASP_REQUIRE_MODEL(test::softmax_model_dir());
  test::TempDir dir;
  std::filesystem::copy_file(test::softmax_model_dir() + "/model.onnx", dir.file("model.onnx"));
  std::ofstream(dir.file("model.json"))
      << std::regex_replace(read(test::softmax_model_dir() + "/model.json"),
                            std::regex("\"probabilities\""), "\"logits\"");
  const auto twice = load(dir.path().string());
  const std::string png = encode(solid(16, 16, test::kRed), ".png");
  const Probabilities once = expected_for(1, 0, 0);
  expect_near_all(twice->classify(png, std::nullopt).probabilities, softmax(once));
}

TEST_F(DnnImageClassifierTest, ChannelOrderMeanAndStdComeFromTheMetadata) {
  test::TempDir bgr_dir;
  copy_model_with(bgr_dir, [](std::string json) {
    return std::regex_replace(json, std::regex("\"RGB\""), "\"BGR\"");
  });
  const std::string red = encode(solid(16, 16, test::kRed), ".png");
  expect_near_all(load(bgr_dir.path().string())->classify(red, std::nullopt).probabilities,
                  expected_for(0, 0, 1));

  test::TempDir normalized_dir;
  copy_model_with(normalized_dir, [](std::string json) {
    json = std::regex_replace(json, std::regex("\"mean\": \\[[^\\]]*\\]"),
                              "\"mean\": [0.5, 0.5, 0.5]");
    return std::regex_replace(json, std::regex("\"std\": \\[[^\\]]*\\]"),
                              "\"std\": [0.5, 0.25, 0.5]");
  });
  // Red becomes ((1-0.5)/0.5, (0-0.5)/0.25, (0-0.5)/0.5) = (1, -2, -1).
  expect_near_all(load(normalized_dir.path().string())->classify(red, std::nullopt).probabilities,
                  expected_for(1, -2, -1));
}

TEST_F(DnnImageClassifierTest, LabelsThatDisagreeWithTheNetworkAreRefusedAtLoad) {
  test::TempDir dir;
  copy_model_with(dir, [](std::string json) {
    return std::regex_replace(json, std::regex(",\\s*\"prismatic_2_finger\""), "");
  });
  ASSERT_EQ(read_model_metadata(dir.path().string()).labels.size(), 3u);
  EXPECT_GRASP_ERROR(load(dir.path().string()), ErrorCode::kInvalidInput,
                     "the network gives 4 outputs but model.json names 3 labels");
}

TEST_F(DnnImageClassifierTest, AMissingOrBrokenNetworkIsRefusedAtLoad) {
  test::TempDir dir;
  std::ofstream(dir.file("model.onnx")) << "not a network";
  std::filesystem::copy_file(test::colour_model_dir() + "/model.json", dir.file("model.json"));
  EXPECT_GRASP_ERROR(load(dir.path().string()), ErrorCode::kInvalidInput, "cannot load");
  std::filesystem::remove(dir.file("model.onnx"));
  EXPECT_GRASP_ERROR(load(dir.path().string()), ErrorCode::kInvalidInput, "cannot load");
}

TEST_F(DnnImageClassifierTest, RefusesBadImagesWithTheDecodersErrors) {
  const auto model = load(test::colour_model_dir());
  EXPECT_GRASP_ERROR(model->classify("", std::nullopt), ErrorCode::kInvalidInput, "empty");
  EXPECT_GRASP_ERROR(model->classify("text", std::nullopt), ErrorCode::kUnsupportedMedia, "");
  EXPECT_GRASP_ERROR(model->classify(test::png_declaring(50000, 50000), std::nullopt),
                     ErrorCode::kTooLarge, "50000x50000");
  const auto strict =
      std::make_unique<DnnImageClassifier>(read_model_metadata(test::colour_model_dir()), 1, 100);
  EXPECT_GRASP_ERROR(strict->classify(encode(solid(20, 20, test::kRed), ".png"), std::nullopt),
                     ErrorCode::kTooLarge, "over the limit of 100");
}

// The features layer's output for the mirror image, refused as classify() refuses; a network
// without a features layer gives none (the colour network's mean colour reads the same mirrored,
// so the hand model's test is the one that tells a mirror from the original).
TEST_F(DnnImageClassifierTest, MirroredFeaturesAreTheFeaturesLayerOnTheMirrorImage) {
  const auto model = load(test::colour_model_dir());
  cv::Mat image = solid(64, 32, test::kRed);
  image(cv::Rect(40, 0, 24, 32)).setTo(test::kBlue);
  cv::Mat mirror;
  cv::flip(image, mirror, 1);
  const std::vector<float> mirrored = model->mirrored_features(encode(image, ".png"));
  const std::vector<float> expected =
      model->classify(encode(mirror, ".png"), std::nullopt).features;
  ASSERT_EQ(mirrored.size(), 3u);
  for (std::size_t i = 0; i < mirrored.size(); ++i) EXPECT_NEAR(mirrored[i], expected[i], 1e-6);
  EXPECT_GRASP_ERROR(model->mirrored_features("text"), ErrorCode::kUnsupportedMedia, "");

  test::TempDir dir;
  copy_model_with(dir, [](std::string json) {
    return std::regex_replace(json, std::regex("\"features_output\": \"features\",\\s*"), "");
  });
  EXPECT_TRUE(load(dir.path().string())->mirrored_features(encode(image, ".png")).empty());
}

TEST_F(DnnImageClassifierTest, IsSafeUnderConcurrentRequests) {
  const auto model = load(test::colour_model_dir(), 2);
  const std::string colours[] = {encode(solid(32, 32, test::kRed), ".png"),
                                 encode(solid(32, 32, test::kGreen), ".png"),
                                 encode(solid(32, 32, test::kBlue), ".png")};
  const Probabilities expected[] = {expected_for(1, 0, 0), expected_for(0, 1, 0),
                                    expected_for(0, 0, 1)};
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        const int c = (t + i) % 3;
        const auto p = model->classify(colours[c], std::nullopt).probabilities;
        for (std::size_t k = 0; k < p.size(); ++k) {
          if (std::abs(p[k] - expected[c][k]) > 1e-5) ++wrong;
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(wrong, 0);
}

TEST_F(DnnImageClassifierTest, LoadModelPicksTheKindFromModelJson) {
  const auto model = load_model(test::colour_model_dir(), {});
  EXPECT_EQ(model->info().kind, "image_cnn");
  test::TempDir dir;
  copy_model_with(dir, [](std::string json) {
    return std::regex_replace(json, std::regex("\"image_cnn\""), "\"crystal_ball\"");
  });
  EXPECT_GRASP_ERROR(load_model(dir.path().string(), {}), ErrorCode::kInvalidInput,
                     "unknown kind 'crystal_ball'");
}

TEST(ToProbabilities, SoftmaxesLogitsAndRenormalizesProbabilities) {
  const cv::Mat logits = (cv::Mat_<float>(1, 2) << 0.0f, std::log(3.0f));
  expect_near_all(to_probabilities(logits, true), {0.25, 0.75});
  const cv::Mat rough = (cv::Mat_<float>(1, 3) << 0.5f, -0.1f, 1.5f);
  expect_near_all(to_probabilities(rough, false), {0.25, 0.0, 0.75});
  const cv::Mat zeros = cv::Mat::zeros(1, 3, CV_32F);
  EXPECT_GRASP_ERROR(to_probabilities(zeros, false), ErrorCode::kInternal, "no usable");
}

}  // namespace
}  // namespace grasp
