#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fusion.h"
#include "grasp_classifier.h"

namespace grasp {

// Maps one hand's 21 landmarks (MediaPipe order: 0 wrist, 1-4 thumb CMC..tip, 5-8 index MCP..tip,
// 9-12 middle, 13-16 ring, 17-20 pinky) to p(g|i) over its labels. Soft and calibrated: it puts
// mass where the landmarks carry evidence and spreads it over the types they cannot separate,
// leaving the choice within such a group to the object's affordance.
class GraspHead {
 public:
  // Reads a weights file written by tools/train_grasp_head.py; invalid_input naming the problem.
  static GraspHead load(const std::string& path);

  const std::vector<std::string>& labels() const;  // grasp ids, in output order
  const Probabilities& prior() const;              // p(g) the head was trained under
  std::string description() const;

  // The features the head computes from a hand (also what a learned head can train on).
  std::vector<float> features(const HandObservation& hand) const;
  std::size_t feature_count() const { return feature_mean_.size(); }
  // p(g|i), one per label.
  Probabilities predict(const HandObservation& hand) const;

 private:
  enum class Activation { kLinear, kTanh };
  struct Layer {
    std::size_t inputs = 0;
    std::size_t outputs = 0;
    std::vector<double> weights;  // outputs x inputs, row-major
    std::vector<double> bias;     // outputs
    Activation activation = Activation::kLinear;
  };

  GraspHead() = default;

  std::string version_;
  std::string description_;
  std::vector<std::string> labels_;
  Probabilities prior_;
  std::vector<double> feature_mean_;
  std::vector<double> feature_scale_;
  std::vector<Layer> layers_;
  double temperature_ = 1.0;
  double prior_mix_ = 0.0;  // share of the prior mixed into every prediction
};

}  // namespace grasp
