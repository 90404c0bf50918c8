#include "palm_detector.h"

#include <algorithm>
#include <opencv2/dnn.hpp>

#include "error.h"
#include "opencv_errors.h"
#include "preprocessing.h"

namespace grasp {
namespace {

constexpr double kSuppressionIou = 0.3;  // MediaPipe's setting for palms

}  // namespace

cv::dnn::Net read_onnx_network(const std::string& path) {
  try {
    cv::dnn::Net net = cv::dnn::readNetFromONNX(path);
    if (net.empty())
      throw Error(ErrorCode::kInvalidInput, "OpenCV read an empty network from " + path);
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return net;
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::kInvalidInput, "cannot load " + path + ": " + e.what());
  }
}

cv::Mat to_rgb_unit_blob(const cv::Mat& bgr) {
  return cv::dnn::blobFromImage(bgr, 1.0 / 255.0, {}, cv::Scalar(), /*swapRB=*/true,
                                /*crop=*/false, CV_32F);
}

PalmDetector::PalmDetector(const std::string& path, std::size_t instances)
    : anchors_(palm_anchors(kInputSize)),
      nets_(std::max<std::size_t>(1, instances), [&path] { return read_onnx_network(path); }) {
  // Fail at start-up, not on the first request, when the file is some other network.
  // Every copy runs once (warm, so the first requests do not allocate); the outputs are checked.
  std::vector<cv::Mat> outs;
  try {
    nets_.for_each([&outs](cv::dnn::Net& net) {
      net.setInput(cv::Mat(std::vector<int>{1, 3, kInputSize, kInputSize}, CV_32F, 0.5f));
      net.forward(outs, std::vector<std::string>{"regressors", "classificators"});
    });
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::kInvalidInput, path + " is not a 192x192 palm detector: " + e.what());
  }
  if (outs.size() != 2 || outs[0].total() != anchors_.size() * 18 ||
      outs[1].total() != anchors_.size()) {
    throw Error(ErrorCode::kInvalidInput,
                path + ": expected regressors 1x" + std::to_string(anchors_.size()) +
                    "x18 and classificators 1x" + std::to_string(anchors_.size()) + "x1");
  }
}

PalmDetector::Input PalmDetector::prepare(const cv::Mat& bgr) {
  Input input;
  input.letterbox = letterbox(bgr, {kInputSize, kInputSize});
  input.blob = to_rgb_unit_blob(input.letterbox.image);
  return input;
}

std::vector<PalmDetection> PalmDetector::detect(const cv::Mat& bgr, double min_score) const {
  return detect(prepare(bgr), min_score);
}

std::vector<PalmDetection> PalmDetector::detect(const Input& input, double min_score) const {
  const Letterbox& boxed = input.letterbox;
  std::vector<cv::Mat> outs;
  {
    auto lease = nets_.borrow();
    try {
      lease.net().setInput(input.blob);
      // OpenCV orders unnamed outputs differently from the ONNX file, so name them.
      lease.net().forward(outs, std::vector<std::string>{"regressors", "classificators"});
    } catch (const cv::Exception& e) {
      throw opencv_failure("the palm detector", e);
    }
  }
  std::vector<PalmDetection> palms = non_max_suppression(
      decode_palms(outs[0].ptr<float>(), outs[1].ptr<float>(), anchors_, kInputSize, min_score),
      kSuppressionIou, Suppression::kWeighted);
  // From normalized letterbox coordinates to the pixels of `bgr`.
  const auto to_image = [&](cv::Point2d p) {
    return cv::Point2d((p.x * kInputSize - boxed.offset.x) / boxed.scale,
                       (p.y * kInputSize - boxed.offset.y) / boxed.scale);
  };
  for (PalmDetection& palm : palms) {
    const cv::Point2d top_left = to_image(palm.box.tl());
    const cv::Point2d bottom_right = to_image(palm.box.br());
    palm.box = cv::Rect2d(top_left, bottom_right);
    for (cv::Point2d& k : palm.keypoints) k = to_image(k);
  }
  return palms;
}

}  // namespace grasp
