#include "jpeg_frames.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include "image_decoder.h"

namespace grasp {
namespace {

std::uint64_t pixels(const JpegFrameHeader& frame) {
  return static_cast<std::uint64_t>(frame.width) * static_cast<std::uint64_t>(frame.height);
}

}  // namespace

std::optional<JpegFrameHeader> largest_jpeg_frame(std::string_view bytes) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  std::optional<JpegFrameHeader> largest;
  // FF Cx, a 2-byte length, the precision, the height, the width, the component count.
  for (std::size_t at = 0; at + 10 <= size;) {
    const void* found = std::memchr(data + at, 0xFF, size - at - 9);
    if (found == nullptr) break;
    at = static_cast<std::size_t>(static_cast<const unsigned char*>(found) - data);
    const unsigned char* p = data + at;
    const unsigned length = (p[2] << 8) | p[3];
    const unsigned precision = p[4], components = p[9];
    const int height = (p[5] << 8) | p[6];
    const int width = (p[7] << 8) | p[8];
    // FFmpeg's MJPEG decoder reads JPEG-LS frames too (SOF55, 0xF7), and any precision from 1
    // to 16 bits (lossless frames take 2 to 16).
    const bool frame_marker = is_jpeg_frame_marker(p[1]) || p[1] == 0xF7;
    if (frame_marker && components >= 1 && components <= 4 && length == 8 + 3 * components &&
        precision >= 1 && precision <= 16 && height > 0 && width > 0) {
      const JpegFrameHeader frame{at, width, height};
      if (!largest || pixels(frame) > pixels(*largest)) largest = frame;
    }
    ++at;
  }
  return largest;
}

std::optional<JpegFrameHeader> largest_jpeg_frame_in_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return largest_jpeg_frame(bytes);
}

}  // namespace grasp
