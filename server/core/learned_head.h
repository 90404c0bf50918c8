#pragma once

#include <memory>
#include <string>
#include <vector>

#include "grasp_classifier.h"
#include "softmax_regression.h"

namespace grasp {

// A head trained on stored annotations, over the features a base model computes.
struct LearnedHead {
  int version = 0;
  std::string base_model;           // the model whose features it reads
  std::vector<std::string> labels;  // grasp ids, in output order
  Probabilities prior;              // label frequencies it was trained under, Laplace-smoothed
  SoftmaxModel model;
  std::string created_at;
  std::size_t examples = 0;        // annotations it was fitted on
  double l2 = 0.0;                 // chosen by cross-validation
  double cv_accuracy = 0.0;        // on its training split
  double held_out_accuracy = 0.0;  // on annotations it never saw
  double baseline_accuracy = 0.0;  // of the head it replaced, on the same annotations
};

// The base model's pipeline (hand detection, landmarks, features) with the learned head on top.
class LearnedHeadClassifier : public GraspClassifier {
 public:
  LearnedHeadClassifier(std::shared_ptr<const GraspClassifier> base, LearnedHead head);

  const ModelInfo& info() const override { return info_; }
  ClassifierOutput classify(std::string_view encoded, const std::optional<Roi>& roi) const override;
  std::optional<ImageSize> declared_size(std::string_view encoded) const override {
    return base_->declared_size(encoded);
  }
  std::size_t max_pixels() const override { return base_->max_pixels(); }
  std::vector<float> mirrored_features(std::string_view encoded) const override {
    return base_->mirrored_features(encoded);
  }
  VideoInfo probe_video(const VideoInput& video, const VideoLimits& limits) const override;
  void classify_video(const VideoInput& video, const VideoLimits& limits,
                      const std::function<void(Frame)>& each) const override;

  const std::shared_ptr<const GraspClassifier>& base() const { return base_; }
  const LearnedHead& head() const { return head_; }

 private:
  // The base's output with p(g|i) from the head, over the features the base gave.
  ClassifierOutput with_head(ClassifierOutput out) const;

  std::shared_ptr<const GraspClassifier> base_;
  LearnedHead head_;
  ModelInfo info_;
};

}  // namespace grasp
