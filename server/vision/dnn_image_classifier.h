#pragma once

#include <memory>

#include "grasp_classifier.h"
#include "model_metadata.h"
#include "net_pool.h"

namespace grasp {

// A plain image CNN read by OpenCV DNN (ONNX, Caffe, TensorFlow, Darknet): the paper's
// classifier. The whole image, or the caller's roi, is preprocessed as the metadata says.
class DnnImageClassifier : public GraspClassifier {
 public:
  // Loads `instances` copies of the network and checks that its output has one value per label.
  DnnImageClassifier(ModelMetadata metadata, std::size_t instances, std::size_t max_pixels);

  const ModelInfo& info() const override { return info_; }
  ClassifierOutput classify(std::string_view encoded, const std::optional<Roi>& roi) const override;
  std::optional<ImageSize> declared_size(std::string_view encoded) const override;
  std::size_t max_pixels() const override { return max_pixels_; }
  std::vector<float> mirrored_features(std::string_view encoded) const override;

 private:
  struct Forward {
    Probabilities probabilities;
    std::vector<float> features;
  };
  Forward forward(const cv::Mat& blob) const;
  // classify() before its cv::Exceptions are translated.
  ClassifierOutput run(std::string_view encoded, const std::optional<Roi>& roi) const;

  ModelMetadata metadata_;
  ModelInfo info_;
  std::size_t max_pixels_;
  mutable NetPool nets_;
  std::vector<std::string> output_names_;  // the output, then the features layer if any
};

// Softmax of logits; a probability output is clamped at zero and renormalized.
Probabilities to_probabilities(const cv::Mat& output, bool logits);

}  // namespace grasp
