// Checks that our ONNX conversions of the MediaPipe Hands models (tools/prepare_models.sh) give
// the same outputs in OpenCV DNN as the reference conversions in the shared folder.
//
// Environment: GRASP_CONVERTED_DIR (OUT_DIR/mediapipe of prepare_models.sh) and GRASP_SHARED_DIR
// (the shared folder, with models/reference/ and data/images/). Skips when either is missing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;

// Largest allowed |ours - reference|, relative to the reference output's largest magnitude.
constexpr double kRelativeTolerance = 1e-3;
// Keeps an all-zero output from demanding bit equality.
constexpr double kAbsoluteFloor = 1e-6;

struct ModelSpec {
  std::string name;  // file stem in GRASP_CONVERTED_DIR
  int input_size;    // square input side; the reference file is <name>_<size>.onnx[.xz]
  std::vector<std::string> outputs;
};

void PrintTo(const ModelSpec& spec, std::ostream* os) { *os << spec.name; }

const std::vector<ModelSpec>& model_specs() {
  static const std::vector<ModelSpec> specs = {
      {"palm_detection_lite", 192, {"regressors", "classificators"}},
      {"palm_detection_full", 192, {"regressors", "classificators"}},
      {"hand_landmark_lite", 224, {"landmarks", "hand_flag", "handedness", "world_landmarks"}},
      {"hand_landmark_full", 224, {"landmarks", "hand_flag", "handedness", "world_landmarks"}},
  };
  return specs;
}

// Returns the directory named by the environment variable, or nullopt if unset or absent.
std::optional<fs::path> directory_from_env(const char* variable) {
  const char* value = std::getenv(variable);
  if (value == nullptr || *value == '\0' || !fs::is_directory(value)) return std::nullopt;
  return fs::path(value);
}

std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Returns the reference ONNX path, decompressing an .xz copy into temp_dir; nullopt if neither
// exists or xz fails.
std::optional<fs::path> reference_model(const fs::path& reference_dir, const ModelSpec& spec,
                                        const fs::path& temp_dir) {
  const std::string file = spec.name + "_" + std::to_string(spec.input_size) + ".onnx";
  if (fs::is_regular_file(reference_dir / file)) return reference_dir / file;
  const fs::path compressed = reference_dir / (file + ".xz");
  if (!fs::is_regular_file(compressed)) return std::nullopt;
  const fs::path target = temp_dir / file;
  const std::string command =
      "xz -dc " + shell_quote(compressed.string()) + " > " + shell_quote(target.string());
  if (std::system(command.c_str()) != 0) return std::nullopt;
  return target;
}

std::vector<fs::path> list_images(const fs::path& images_dir) {
  std::vector<fs::path> images;
  if (!fs::is_directory(images_dir)) return images;
  for (const auto& entry : fs::directory_iterator(images_dir)) {
    std::string extension = entry.path().extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (extension == ".jpg" || extension == ".jpeg" || extension == ".png" || extension == ".bmp") {
      images.push_back(entry.path());
    }
  }
  std::sort(images.begin(), images.end());
  return images;
}

// Pads the image to a centred black square, then makes the 1x3xSxS RGB [0,1] input blob.
cv::Mat letterboxed_blob(const cv::Mat& image, int size) {
  const int side = std::max(image.rows, image.cols);
  const int top = (side - image.rows) / 2;
  const int left = (side - image.cols) / 2;
  cv::Mat square;
  cv::copyMakeBorder(image, square, top, side - image.rows - top, left, side - image.cols - left,
                     cv::BORDER_CONSTANT, cv::Scalar());
  return cv::dnn::blobFromImage(square, 1 / 255.0, cv::Size(size, size), cv::Scalar(),
                                /*swapRB=*/true);
}

// Forwards by name: getUnconnectedOutLayersNames() does not follow the ONNX output order.
std::vector<cv::Mat> run(cv::dnn::Net& net, const cv::Mat& blob,
                         const std::vector<std::string>& outputs) {
  net.setInput(blob);
  std::vector<cv::Mat> results;
  net.forward(results, std::vector<cv::String>(outputs.begin(), outputs.end()));
  return results;
}

std::vector<std::string> sorted_output_names(const cv::dnn::Net& net) {
  std::vector<std::string> names;
  for (const auto& name : net.getUnconnectedOutLayersNames()) names.push_back(name);
  std::sort(names.begin(), names.end());
  return names;
}

class ConvertedModelTest : public testing::TestWithParam<ModelSpec> {};

TEST_P(ConvertedModelTest, MatchesReferenceOnEveryImage) {
  const ModelSpec& spec = GetParam();
  const auto converted_dir = directory_from_env("GRASP_CONVERTED_DIR");
  const auto shared_dir = directory_from_env("GRASP_SHARED_DIR");
  if (!converted_dir) GTEST_SKIP() << "GRASP_CONVERTED_DIR unset or not a directory";
  if (!shared_dir) GTEST_SKIP() << "GRASP_SHARED_DIR unset or not a directory";

  const fs::path ours_path = *converted_dir / (spec.name + ".onnx");
  ASSERT_TRUE(fs::is_regular_file(ours_path))
      << ours_path << " missing: run tools/prepare_models.sh OUT_DIR";
  const grasp::test::TempDir temp_dir;
  const auto reference_path =
      reference_model(*shared_dir / "models" / "reference", spec, temp_dir.path());
  ASSERT_TRUE(reference_path) << "no usable reference for " << spec.name << " in "
                              << *shared_dir / "models" / "reference";
  const std::vector<fs::path> images = list_images(*shared_dir / "data" / "images");
  ASSERT_FALSE(images.empty()) << "no images in " << *shared_dir / "data" / "images";

  cv::dnn::Net ours = cv::dnn::readNetFromONNX(ours_path.string());
  cv::dnn::Net reference = cv::dnn::readNetFromONNX(reference_path->string());
  std::vector<std::string> expected_names = spec.outputs;
  std::sort(expected_names.begin(), expected_names.end());
  ASSERT_EQ(sorted_output_names(ours), expected_names);
  ASSERT_EQ(sorted_output_names(reference), expected_names);

  for (const fs::path& image_path : images) {
    SCOPED_TRACE(image_path.filename().string());
    const cv::Mat image = cv::imread(image_path.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << "cannot read " << image_path;
    const cv::Mat blob = letterboxed_blob(image, spec.input_size);
    const std::vector<cv::Mat> got = run(ours, blob, spec.outputs);
    const std::vector<cv::Mat> want = run(reference, blob, spec.outputs);
    for (size_t i = 0; i < spec.outputs.size(); ++i) {
      SCOPED_TRACE(spec.outputs[i]);
      ASSERT_EQ(got[i].size, want[i].size);
      const double scale = cv::norm(want[i], cv::NORM_INF);
      EXPECT_LE(cv::norm(got[i], want[i], cv::NORM_INF),
                kRelativeTolerance * scale + kAbsoluteFloor);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(MediaPipeHands, ConvertedModelTest, testing::ValuesIn(model_specs()),
                         [](const testing::TestParamInfo<ModelSpec>& spec) {
                           return spec.param.name;
                         });

}  // namespace
