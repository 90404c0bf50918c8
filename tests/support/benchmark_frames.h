#pragma once

// The images the hand benchmarks and surveys make (bench/), made the same way for the tests that
// check what they cost the hand search (tests/server/vision/hands).

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace grasp::test {

// A camera's 640x480 frame of `photo`: fitted in whole, keeping its aspect, on grey.
inline cv::Mat camera_frame(const cv::Mat& photo) {
  const double scale = std::min(640.0 / photo.cols, 480.0 / photo.rows);
  cv::Mat resized;
  cv::resize(photo, resized, {}, scale, scale, cv::INTER_AREA);
  cv::Mat frame(480, 640, CV_8UC3, cv::Scalar::all(128));
  resized.copyTo(frame(
      cv::Rect((640 - resized.cols) / 2, (480 - resized.rows) / 2, resized.cols, resized.rows)));
  return frame;
}

// The hand crop the benchmarks cut: a square `margin` times the landmarks' box around them, kept
// inside an image of `size`.
inline cv::Rect hand_square(const std::vector<cv::Point3d>& points, cv::Size size,
                            double margin = 1.4) {
  double left = 1e300, top = 1e300, right = -1e300, bottom = -1e300;
  for (const cv::Point3d& p : points) {
    left = std::min(left, p.x);
    right = std::max(right, p.x);
    top = std::min(top, p.y);
    bottom = std::max(bottom, p.y);
  }
  const double side = std::min({margin * std::max(right - left, bottom - top),
                                static_cast<double>(size.width), static_cast<double>(size.height)});
  const double x = std::clamp((left + right - side) / 2, 0.0, size.width - side);
  const double y = std::clamp((top + bottom - side) / 2, 0.0, size.height - side);
  return {static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)),
          static_cast<int>(side), static_cast<int>(side)};
}

// Copy `v` of the 8 orientations: v / 4 mirrors, v % 4 quarter turns clockwise.
inline cv::Mat dihedral_copy(const cv::Mat& image, int v) {
  cv::Mat out = image.clone();
  if (v >= 4) cv::flip(out, out, 1);
  static const cv::RotateFlags kTurns[] = {cv::ROTATE_90_CLOCKWISE, cv::ROTATE_180,
                                           cv::ROTATE_90_COUNTERCLOCKWISE};
  if (v % 4 != 0) cv::rotate(out, out, kTurns[v % 4 - 1]);
  return out;
}

}  // namespace grasp::test
