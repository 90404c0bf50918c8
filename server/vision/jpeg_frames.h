#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace grasp {

// A JPEG frame header (SOF) found in a file, and what it states.
struct JpegFrameHeader {
  std::uint64_t offset = 0;  // of its marker in the file
  int width = 0;
  int height = 0;
};

// The largest (by pixels) of the JPEG frame headers anywhere in `bytes`, whatever container
// structure holds them; nullopt when there is none. Each MJPEG frame states its own size, which
// the container's header need not match, and FFmpeg decodes a frame at the size it states before
// scaling it to the header's; its demuxer also finds frames a strict walk of the container would
// pass over (nested lists, chunks it re-syncs past). So every SOF marker of the file is read,
// with the checks FFmpeg's own decoder makes of one (its length is 8 + 3 per component, 1 to 4
// components, a precision of 8, 12 or 16 bits, a height and width over 0), in one pass.
std::optional<JpegFrameHeader> largest_jpeg_frame(std::string_view bytes);

// largest_jpeg_frame() of the file at `path` (read whole: a video is at most --max-body-mb).
std::optional<JpegFrameHeader> largest_jpeg_frame_in_file(const std::string& path);

}  // namespace grasp
