#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace grasp {

// A JPEG frame of an AVI file, as its own header (SOF) gives it.
struct AviJpegFrame {
  std::size_t index = 0;  // among the file's video chunks, from 0
  int width = 0;
  int height = 0;
};

// The largest JPEG frame (by pixels) among the video chunks ("##dc", "##db") of the AVI file at
// `path`, read from the chunks' JPEG headers without decoding any; nullopt when no chunk holds a
// JPEG. Each MJPEG frame states its own size, which the container's header need not match, and
// FFmpeg decodes a frame at the size it states before scaling it to the header's: so a frame's
// pixels are checked here, before any is decoded. Chunks of other codecs are passed over;
// OpenDML continuations ("RIFF AVIX") are read too. A file that is not RIFF gives nullopt.
std::optional<AviJpegFrame> largest_avi_jpeg_frame(const std::string& path);

}  // namespace grasp
