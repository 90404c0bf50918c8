#pragma once

#include <zlib.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

namespace grasp::test {

// A solid image in OpenCV's BGR order.
inline cv::Mat solid(int width, int height, const cv::Scalar& bgr) {
  return cv::Mat(height, width, CV_8UC3, bgr);
}

inline const cv::Scalar kRed{0, 0, 255};
inline const cv::Scalar kGreen{0, 255, 0};
inline const cv::Scalar kBlue{255, 0, 0};

// The image encoded by OpenCV: ".png", ".jpg", ".bmp" or ".webp".
inline std::string encode(const cv::Mat& image, const std::string& extension,
                          const std::vector<int>& params = {}) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(extension, image, bytes, params)) return {};
  return std::string(bytes.begin(), bytes.end());
}

inline std::string be32(std::uint32_t value) {
  return {static_cast<char>(value >> 24), static_cast<char>(value >> 16),
          static_cast<char>(value >> 8), static_cast<char>(value)};
}

// A PNG chunk: length, type, data and the CRC-32 (zlib's) of type and data.
inline std::string png_chunk(const std::string& type, const std::string& data) {
  const std::string typed = type + data;
  const uLong crc =
      ::crc32(0, reinterpret_cast<const Bytef*>(typed.data()), static_cast<uInt>(typed.size()));
  return be32(static_cast<std::uint32_t>(data.size())) + typed +
         be32(static_cast<std::uint32_t>(crc));
}

// A well-formed PNG, under 100 bytes, that declares width x height 8-bit RGB pixels: IHDR, one
// IDAT holding a valid (empty) zlib stream, IEND, each with its correct CRC. A decoder that
// trusts the header allocates width·height·3 bytes before finding the data short.
inline std::string png_declaring(std::uint32_t width, std::uint32_t height) {
  const std::string signature = "\x89PNG\r\n\x1A\n";
  const std::string ihdr = be32(width) + be32(height) + std::string("\x08\x02\x00\x00\x00", 5);
  const std::string empty_zlib("\x78\x9C\x03\x00\x00\x00\x00\x01", 8);
  return signature + png_chunk("IHDR", ihdr) + png_chunk("IDAT", empty_zlib) +
         png_chunk("IEND", "");
}

// Standard base64, for JSON bodies that carry images.
inline std::string base64(const std::string& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63],
            kAlphabet[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

}  // namespace grasp::test
