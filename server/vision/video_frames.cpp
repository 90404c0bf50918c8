#include "video_frames.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/videoio.hpp>

#include "error.h"
#include "image_decoder.h"
#include "jpeg_frames.h"

namespace grasp {
namespace {

[[noreturn]] void too_large(const std::string& message) {
  throw Error(ErrorCode::kTooLarge, message);
}

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// The sampled frames among the first `frames` of a video at `fps`.
std::size_t count_sampled(std::size_t frames, double fps, double sample_fps) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < frames; ++i) n += sampled(i, fps, sample_fps) ? 1 : 0;
  return n;
}

void check_declared(const VideoInfo& info, const VideoLimits& limits) {
  const double pixels = static_cast<double>(info.width) * info.height;
  if (limits.max_frame_pixels > 0 && pixels > static_cast<double>(limits.max_frame_pixels)) {
    too_large("the video's frames are " + std::to_string(info.width) + "x" +
              std::to_string(info.height) + ", over the limit of " +
              std::to_string(limits.max_frame_pixels) + " pixels a frame (--max-image-pixels)");
  }
  if (info.seconds > limits.max_seconds) {
    too_large("the video lasts " + number(info.seconds) + " s, over the limit of " +
              number(limits.max_seconds) + " s (--max-video-seconds)");
  }
  if (info.sampled_frames > limits.max_frames) {
    too_large("the video has " + std::to_string(info.sampled_frames) +
              " frames to analyse, over the limit of " + std::to_string(limits.max_frames) +
              " (--max-video-frames; sample fewer with fps)");
  }
}

std::string file_head(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char bytes[16] = {};
  in.read(bytes, sizeof bytes);
  return std::string(bytes, static_cast<std::size_t>(in.gcount()));
}

}  // namespace

std::optional<std::string> video_container(std::string_view head) {
  const auto at = [&head](std::size_t offset, std::string_view magic) {
    return head.size() >= offset + magic.size() && head.substr(offset, magic.size()) == magic;
  };
  if (at(4, "ftyp") || at(4, "moov") || at(4, "mdat") || at(4, "free") || at(4, "wide")) {
    return "MP4/QuickTime";
  }
  if (at(0, "\x1A\x45\xDF\xA3")) return "WebM/Matroska";
  if (at(0, "RIFF") && at(8, "AVI ")) return "AVI";
  if (at(0, "OggS")) return "Ogg";
  if (at(0, std::string_view("\x00\x00\x01\xBA", 4)) ||
      at(0, std::string_view("\x00\x00\x01\xB3", 4))) {
    return "MPEG";
  }
  return std::nullopt;
}

bool sampled(std::size_t index, double fps, double sample_fps) {
  if (sample_fps <= 0.0 || sample_fps >= fps || index == 0) return true;
  const auto slot = [&](std::size_t i) {
    // A hair under the frame's time, so that 30 fps sampled at 10 keeps frames 0, 3, 6, ...
    return static_cast<long long>(std::floor(static_cast<double>(i) * sample_fps / fps + 1e-9));
  };
  return slot(index) != slot(index - 1);
}

VideoFrames::VideoFrames(const VideoInput& video, const VideoLimits& limits)
    : video_(video), limits_(limits) {
  if (!(video.sample_fps >= 0.0) || !std::isfinite(video.sample_fps)) {
    throw Error(ErrorCode::kInvalidInput, "fps must be a positive number, or 0 for every frame");
  }
  if (video.path.empty()) {
    if (video.frames.empty()) throw Error(ErrorCode::kInvalidInput, "no frames were sent");
    if (!(video.frames_fps > 0.0) || !std::isfinite(video.frames_fps)) {
      throw Error(ErrorCode::kInvalidInput, "frames_fps must be a positive number");
    }
    const ImageHeader header = read_image_header(video.frames.front());
    info_.fps = video.frames_fps;
    info_.frames = video.frames.size();
    info_.seconds = static_cast<double>(info_.frames) / info_.fps;
    info_.width = static_cast<int>(header.width);
    info_.height = static_cast<int>(header.height);
    info_.sampled_frames = count_sampled(info_.frames, info_.fps, video.sample_fps);
    check_declared(info_, limits_);
    return;
  }
  const std::optional<std::string> container = video_container(file_head(video.path));
  if (!container) {
    throw Error(ErrorCode::kUnsupportedMedia,
                "the file is not a video read here: send MP4 (H.264), WebM, AVI (MJPEG), Ogg or "
                "MPEG");
  }
  // FFmpeg decodes an MJPEG frame at the size it states, whatever the header says, before
  // scaling it to the header's, and may decode one already while opening: an AVI's JPEG frames
  // are held to the limit from their own headers first.
  if (*container == "AVI" && limits_.max_frame_pixels > 0) {
    if (const auto largest = largest_jpeg_frame_in_file(video.path)) {
      const double pixels = static_cast<double>(largest->width) * largest->height;
      if (pixels > static_cast<double>(limits_.max_frame_pixels)) {
        too_large("a frame of the video (its JPEG header at byte " +
                  std::to_string(largest->offset) + ") is " + std::to_string(largest->width) + "x" +
                  std::to_string(largest->height) + ", over the limit of " +
                  std::to_string(limits_.max_frame_pixels) +
                  " pixels a frame (--max-image-pixels)");
      }
    }
  }
  capture_ = std::make_unique<cv::VideoCapture>();
  bool opened = false;
  try {
    opened = capture_->open(video.path, cv::CAP_FFMPEG);
  } catch (const cv::Exception&) {
    opened = false;
  }
  if (!opened) {
    throw Error(ErrorCode::kUnsupportedMedia,
                "the video does not decode (damaged, or a codec this server's FFmpeg lacks)");
  }
  info_.fps = capture_->get(cv::CAP_PROP_FPS);
  info_.width = static_cast<int>(capture_->get(cv::CAP_PROP_FRAME_WIDTH));
  info_.height = static_cast<int>(capture_->get(cv::CAP_PROP_FRAME_HEIGHT));
  if (!(info_.fps > 0.0) || !std::isfinite(info_.fps) || info_.fps > 1000.0) {
    throw Error(ErrorCode::kUnsupportedMedia, "the video declares no usable frame rate");
  }
  if (info_.width <= 0 || info_.height <= 0) {
    throw Error(ErrorCode::kUnsupportedMedia, "the video declares no frame size");
  }
  const double declared = capture_->get(cv::CAP_PROP_FRAME_COUNT);
  // A count past the duration limit is refused as it stands, before counting samples up to it.
  const double most = limits_.max_seconds * info_.fps + 1.0;
  const double counted = declared > 0.0 && std::isfinite(declared) ? declared : 0.0;
  info_.frames = static_cast<std::size_t>(std::min(counted, most));
  info_.seconds = counted / info_.fps;
  info_.sampled_frames = count_sampled(info_.frames, info_.fps, video.sample_fps);
  check_declared(info_, limits_);
}

VideoFrames::~VideoFrames() = default;

void VideoFrames::check_decoded(const Frame& frame) {
  // The container's count can be missing or wrong: what decodes is held to the same limits.
  if (frame.bgr.cols != info_.width || frame.bgr.rows != info_.height) {
    VideoInfo seen = info_;
    seen.width = frame.bgr.cols;
    seen.height = frame.bgr.rows;
    seen.seconds = 0.0;
    seen.sampled_frames = 0;
    check_declared(seen, limits_);
  }
  if (frame.time >= limits_.max_seconds + 1e-9) {
    too_large("the video runs past the limit of " + number(limits_.max_seconds) +
              " s (--max-video-seconds)");
  }
  if (emitted_ > limits_.max_frames) {
    too_large("the video has more than " + std::to_string(limits_.max_frames) +
              " frames to analyse (--max-video-frames; sample fewer with fps)");
  }
}

std::optional<VideoFrames::Frame> VideoFrames::next() {
  std::optional<Frame> frame = video_.path.empty() ? next_from_images() : next_from_file();
  if (frame) {
    ++emitted_;
    check_decoded(*frame);
  } else if (emitted_ == 0 && !video_.path.empty()) {
    // The container's header read, but not one frame decodes: not a video this server can read.
    throw Error(ErrorCode::kUnsupportedMedia, "no frame of the video decodes");
  }
  return frame;
}

std::optional<VideoFrames::Frame> VideoFrames::next_from_file() {
  Frame frame;
  while (true) {
    if (!capture_->grab()) return std::nullopt;
    const std::size_t index = position_++;
    if (!sampled(index, info_.fps, video_.sample_fps)) {
      // Grabbed is decoded: a sparse sampling of a long video of large frames costs seconds here.
      stop_if_abandoned(video_.abandoned);
      continue;
    }
    if (!capture_->retrieve(frame.bgr) || frame.bgr.empty()) return std::nullopt;
    frame.index = index;
    frame.time = static_cast<double>(index) / info_.fps;
    return frame;
  }
}

std::optional<VideoFrames::Frame> VideoFrames::next_from_images() {
  while (position_ < video_.frames.size()) {
    const std::size_t index = position_++;
    if (!sampled(index, info_.fps, video_.sample_fps)) continue;
    Frame frame;
    // decode_image takes 0 as a limit of 0; here 0 means none (the side limit still holds).
    const std::size_t most = limits_.max_frame_pixels > 0 ? limits_.max_frame_pixels
                                                          : std::numeric_limits<std::size_t>::max();
    frame.bgr = decode_image(video_.frames[index], most, &frame.note);
    frame.index = index;
    frame.time = static_cast<double>(index) / info_.fps;
    return frame;
  }
  return std::nullopt;
}

}  // namespace grasp
