#pragma once

// Videos the tests make themselves, with cv::VideoWriter through Debian's FFmpeg: a photo moved a
// few pixels a frame (a hand that barely moves), or a cut from one photo to another.

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

namespace grasp::test {

// `photo` scaled to fit `size` (aspect kept, the rest grey), moved by (dx, dy) pixels.
inline cv::Mat placed(const cv::Mat& photo, cv::Size size, double dx, double dy) {
  const double scale = std::min(size.width / static_cast<double>(photo.cols),
                                size.height / static_cast<double>(photo.rows));
  cv::Matx23d affine(scale, 0, (size.width - scale * photo.cols) / 2 + dx, 0, scale,
                     (size.height - scale * photo.rows) / 2 + dy);
  cv::Mat out;
  cv::warpAffine(photo, out, affine, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar(128, 128, 128));
  return out;
}

// `frames` frames of `photo` in `size`, frame i moved by i x (dx, dy).
inline std::vector<cv::Mat> moving_clip(const cv::Mat& photo, cv::Size size, int frames, double dx,
                                        double dy) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < frames; ++i) out.push_back(placed(photo, size, i * dx, i * dy));
  return out;
}

// Writes `frames` at `fps` with `fourcc` ("MJPG" in .avi, "VP80" in .webm, "avc1" in .mp4, ...);
// false when this OpenCV and FFmpeg cannot write it.
inline bool write_video(const std::string& path, const std::vector<cv::Mat>& frames, double fps,
                        const std::string& fourcc) {
  if (frames.empty()) return false;
  cv::VideoWriter writer;
  const int code = cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]);
  try {
    if (!writer.open(path, cv::CAP_FFMPEG, code, fps, frames.front().size())) return false;
    for (const cv::Mat& frame : frames) writer.write(frame);
  } catch (const cv::Exception&) {
    return false;
  }
  writer.release();
  return true;
}

}  // namespace grasp::test
