#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "error.h"
#include "roi.h"

namespace grasp {

// A demonstration to classify frame by frame: a video file, or encoded images taken as frames.
struct VideoInput {
  std::string path;                      // a video file on disk; empty for `frames`
  std::vector<std::string_view> frames;  // encoded images (JPEG, PNG), in order
  double frames_fps = 1.0;               // the rate `frames` were taken at: frame i is at i / fps
  double sample_fps = 0.0;               // frames analysed per second; 0 for every frame
  std::optional<Roi> roi;                // where a lost hand is searched for
  // Asked before each frame is decoded, sampled or not: true stops the video with unavailable
  // (see stop_if_abandoned). May be empty.
  std::function<bool()> abandoned = {};
};

// unavailable when `abandoned` says the video's client went away or the server's drain stopped
// waiting: what is left of the video would be decoded for no one.
inline void stop_if_abandoned(const std::function<bool()>& abandoned) {
  if (abandoned && abandoned()) {
    throw Error(ErrorCode::kUnavailable,
                "the video's recognition stopped: its client went away or the server is "
                "stopping");
  }
}

// What one request may make the server decode (--max-video-seconds, --max-video-frames, and
// --max-image-pixels for each frame); too_large past any of them, before a network runs when
// the container declares it.
struct VideoLimits {
  double max_seconds = 120.0;
  std::size_t max_frames = 3600;     // sampled frames
  std::size_t max_frame_pixels = 0;  // 0: no limit
};

// What a video is, from its container (or the frames' count and rate).
struct VideoInfo {
  double fps = 0.0;
  std::size_t frames = 0;          // all frames, as the container declares them
  std::size_t sampled_frames = 0;  // of those, the ones that will be analysed
  double seconds = 0.0;
  int width = 0;
  int height = 0;
};

}  // namespace grasp
