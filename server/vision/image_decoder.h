#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace grasp {

enum class ImageFormat { kJpeg, kPng, kBmp, kWebp };

struct ImageHeader {
  ImageFormat format;
  long long width = 0;
  long long height = 0;
};

const char* to_string(ImageFormat format);

// The format and declared size, read from the first bytes without decoding anything.
// unsupported_media for formats other than JPEG, PNG, BMP and WebP; invalid_input for empty or
// truncated headers.
ImageHeader read_image_header(std::string_view bytes);

// Whether a JPEG marker (the byte after 0xFF) starts a frame header (SOF0-SOF15).
bool is_jpeg_frame_marker(std::uint8_t marker);

// OpenCV's warps address pixels with 16-bit coordinates (remap() asserts on a side of SHRT_MAX),
// so no side may reach it, whatever the pixel limit.
constexpr long long kMaxImageSide = 32766;

// Decodes to 8-bit BGR, applying EXIF orientation. Refuses images declaring more than
// max_pixels, or a side over kMaxImageSide, before allocating them (too_large), and truncated
// or structurally broken files (invalid_input). A file that decodes despite damaged data (a
// JPEG that libjpeg warns about) is returned, and `damage`, when given, says what was wrong.
cv::Mat decode_image(std::string_view bytes, std::size_t max_pixels,
                     std::optional<std::string>* damage);
inline cv::Mat decode_image(std::string_view bytes, std::size_t max_pixels) {
  return decode_image(bytes, max_pixels, nullptr);
}

}  // namespace grasp
