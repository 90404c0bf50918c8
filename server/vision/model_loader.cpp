#include "model_loader.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "dnn_image_classifier.h"
#include "error.h"
#include "hand_landmark_classifier.h"
#include "model_json.h"
#include "model_metadata.h"
#include "sha256.h"

namespace grasp {
namespace {

// The "kind" field alone: each kind reads the rest of model.json in its own way.
std::string read_kind(const std::string& directory) {
  return read_model_json(directory, [](const nlohmann::json& meta) {
    return meta.value("kind", std::string("image_cnn"));
  });
}

std::shared_ptr<const GraspClassifier> load_kind(const std::string& directory,
                                                 const ModelLoadOptions& options) {
  const std::string kind = read_kind(directory);
  if (kind == "image_cnn") {
    return std::make_shared<DnnImageClassifier>(read_model_metadata(directory), options.instances,
                                                options.max_pixels);
  }
  if (kind == "mediapipe_hands") {
    return load_hand_landmark_classifier(directory, options.instances, options.max_pixels);
  }
  throw Error(ErrorCode::kInvalidInput, directory + "/model.json: unknown kind '" + kind +
                                            "' (known: image_cnn, mediapipe_hands)");
}

}  // namespace

void set_inference_threads(std::size_t threads) {
  if (threads > 0) cv::setNumThreads(static_cast<int>(threads));
}

std::shared_ptr<const GraspClassifier> load_model(const std::string& directory,
                                                  const ModelLoadOptions& options) {
  return load_kind(directory, options);
}

std::string fingerprint_of(const std::string& directory) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::string all;
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    all += file.filename().string() + '\0';
    all.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    all += '\0';
  }
  return sha256_hex(all).substr(0, 16);
}

ServingModel load_serving_model(const std::string& directory, const ModelLoadOptions& options) {
  // Loaded first: its errors say what is wrong with the directory.
  auto classifier = load_model(directory, options);
  return serving_model(std::move(classifier), fingerprint_of(directory));
}

}  // namespace grasp
