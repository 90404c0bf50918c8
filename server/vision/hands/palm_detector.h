#pragma once

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "net_pool.h"
#include "palm_decoding.h"
#include "preprocessing.h"

namespace grasp {

// The MediaPipe palm detector: finds palms in an image, letterboxed to its 192x192 input.
// Safe to call from many threads; each call borrows one of `instances` network copies.
// The network is fully convolutional and runs at 192x160 too (a 4:3 frame with less padding, a
// sixth less work), but there it moved the 640x480 frame's palm keypoints by up to 12 input
// pixels and raised a false palm on parrot.jpg to 0.53: the square input stays.
class PalmDetector {
 public:
  static constexpr int kInputSize = 192;

  // invalid_input when the file does not load or its outputs have the wrong shape.
  PalmDetector(const std::string& path, std::size_t instances);

  // `bgr` letterboxed to the input and made a blob: the preprocessing, apart so it can be timed.
  struct Input {
    cv::Mat blob;
    Letterbox letterbox;
  };
  static Input prepare(const cv::Mat& bgr);

  // Palms in `bgr` scoring at least `min_score`, in its pixel coordinates, best first, after
  // weighted non-maximum suppression.
  std::vector<PalmDetection> detect(const cv::Mat& bgr, double min_score) const;
  std::vector<PalmDetection> detect(const Input& input, double min_score) const;

 private:
  std::vector<cv::Point2d> anchors_;
  mutable NetPool nets_;
};

// Reads an ONNX network for OpenCV's own CPU backend; invalid_input naming the file on failure.
cv::dnn::Net read_onnx_network(const std::string& path);

// An 8-bit BGR image already at the network's size to a 1x3xHxW RGB blob in [0, 1].
cv::Mat to_rgb_unit_blob(const cv::Mat& bgr);

}  // namespace grasp
