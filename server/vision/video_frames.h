#pragma once

#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "video_input.h"

namespace cv {
class VideoCapture;
}

namespace grasp {

// The container `head` (a file's first bytes) starts like: "MP4/QuickTime", "WebM/Matroska",
// "AVI", "Ogg", "MPEG"; nullopt for anything else. FFmpeg would open more (a JPEG as a one-frame
// video, a playlist naming other files), so only these are given to it.
std::optional<std::string> video_container(std::string_view head);

// Which frames sampling at `sample_fps` (0: all) keeps of a video at `fps`: the first, and
// each one whose time enters a new 1 / sample_fps interval.
bool sampled(std::size_t index, double fps, double sample_fps);

// The sampled frames of a video, decoded one at a time, within the limits. The constructor
// checks the container (unsupported_media when it is not a video read here) and what it declares
// (too_large past a limit); next() checks again what the decoding finds.
class VideoFrames {
 public:
  VideoFrames(const VideoInput& video, const VideoLimits& limits);
  ~VideoFrames();
  VideoFrames(const VideoFrames&) = delete;
  VideoFrames& operator=(const VideoFrames&) = delete;

  const VideoInfo& info() const { return info_; }

  struct Frame {
    cv::Mat bgr;
    std::size_t index = 0;
    double time = 0.0;
    std::optional<std::string> note;  // set when an image decoded despite damaged data
  };
  // The next sampled frame; nullopt after the last.
  std::optional<Frame> next();

 private:
  std::optional<Frame> next_from_file();
  std::optional<Frame> next_from_images();
  void check_decoded(const Frame& frame);

  const VideoInput& video_;
  VideoLimits limits_;
  VideoInfo info_;
  std::unique_ptr<cv::VideoCapture> capture_;
  std::size_t position_ = 0;  // index of the next frame to read
  std::size_t emitted_ = 0;
};

}  // namespace grasp
