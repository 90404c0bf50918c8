#pragma once

#include <array>
#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "grasp_classifier.h"
#include "net_pool.h"

namespace grasp {

// What the MediaPipe hand landmark model says about one 224x224 hand crop.
struct CropLandmarks {
  std::vector<cv::Point3d> points;  // 21; x, y in crop pixels, z in the same scale, relative
  std::vector<Point3> world;        // 21, metres, hand-centred
  double presence = 0.0;            // hand_flag: p(a hand fills the crop)
  double right_score = 0.0;         // handedness output: p(right) on unmirrored photos
  // What the crop looks like to the network, for a learned head: its pooled penultimate features
  // (1152 in MediaPipe's full and lite models), then the output of its last residual block (the
  // 7x7 map those features expand; 192 channels in the full model, 112 in the lite) averaged
  // whole and over each quadrant (pool_whole_and_quadrants): where in the crop the fingers and
  // the object are, which the pooled features average away. Empty when the file has no pooled
  // features layer; the pooled features alone when it has no such block before them.
  std::vector<float> embedding;
};

// The MediaPipe hand landmark model. Safe to call from many threads; each call borrows one of
// `instances` network copies.
class LandmarkModel {
 public:
  static constexpr int kInputSize = 224;
  static constexpr int kLandmarks = 21;

  // invalid_input when the file does not load or its outputs have the wrong shape.
  LandmarkModel(const std::string& path, std::size_t instances);

  // `crop` is 8-bit BGR, kInputSize square.
  CropLandmarks run(const cv::Mat& crop) const;
  // run() after its preprocessing: `blob` is to_rgb_unit_blob of such a crop.
  CropLandmarks forward(const cv::Mat& blob) const;
  // Entries of CropLandmarks::embedding: 0 when the network has no pooled features layer.
  std::size_t embedding_size() const { return embedding_size_; }

 private:
  mutable NetPool nets_;
  std::vector<std::string> outputs_;  // the four named outputs, then the embedding's layers
  std::size_t embedding_size_ = 0;
};

// A 1xCxHxW float map averaged over the whole of it, then over its top-left, top-right,
// bottom-left and bottom-right quadrants (the middle row and column go to the lower and right
// ones when H or W is odd): 5 x C values, the whole map's C first.
std::vector<float> pool_whole_and_quadrants(const cv::Mat& map);

}  // namespace grasp
