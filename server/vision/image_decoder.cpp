#include "image_decoder.h"

#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "error.h"
#include "jpeg_decoder.h"
#include "opencv_errors.h"

namespace grasp {
namespace {

std::uint32_t be16(std::string_view b, std::size_t at) {
  return (static_cast<std::uint8_t>(b[at]) << 8) | static_cast<std::uint8_t>(b[at + 1]);
}
std::uint32_t be32(std::string_view b, std::size_t at) {
  return (be16(b, at) << 16) | be16(b, at + 2);
}
std::uint32_t le16(std::string_view b, std::size_t at) {
  return static_cast<std::uint8_t>(b[at]) | (static_cast<std::uint8_t>(b[at + 1]) << 8);
}
std::uint32_t le24(std::string_view b, std::size_t at) {
  return le16(b, at) | (static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + 2])) << 16);
}
std::uint32_t le32(std::string_view b, std::size_t at) {
  return le16(b, at) | (le16(b, at + 2) << 16);
}

[[noreturn]] void truncated(const char* format) {
  throw Error(ErrorCode::kInvalidInput, std::string("the ") + format + " image is truncated");
}

void need(std::string_view bytes, std::size_t size, const char* format) {
  if (bytes.size() < size) truncated(format);
}

ImageHeader png_header(std::string_view b) {
  need(b, 24, "PNG");
  if (b.substr(12, 4) != "IHDR") throw Error(ErrorCode::kInvalidInput, "the PNG has no IHDR chunk");
  return {ImageFormat::kPng, be32(b, 16), be32(b, 20)};
}

// The frame header libjpeg will decode, found as its marker reader (jdmarker.c) finds it, so that
// the size checked is the size decoded: between segments, bytes other than 0xFF are skipped, a run
// of 0xFF is fill, and 0xFF 0x00 is no marker (stuffed data) but skipped too. Treating 0xFF 0x00
// as a segment with a length let a 16x16 frame header stand after a hidden 30000x30000 one that
// libjpeg decoded. What libjpeg refuses (a second SOI, a marker it does not know, a scan or the
// end before any frame) is refused here; a segment length below 2, which it would step over, is
// refused too.
ImageHeader jpeg_header(std::string_view b) {
  std::size_t at = 2;  // after SOI
  while (true) {
    while (at < b.size() && static_cast<std::uint8_t>(b[at]) != 0xFF) ++at;          // junk
    while (at + 1 < b.size() && static_cast<std::uint8_t>(b[at + 1]) == 0xFF) ++at;  // fill
    need(b, at + 2, "JPEG");
    const auto marker = static_cast<std::uint8_t>(b[at + 1]);
    at += 2;
    if (marker == 0x00) continue;  // stuffed data, not a marker
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // TEM, RSTn: no length
    if (marker == 0xD8) throw Error(ErrorCode::kInvalidInput, "the JPEG has a second start");
    if (marker == 0xD9 || marker == 0xDA) {
      throw Error(ErrorCode::kInvalidInput, "the JPEG has no frame header");
    }
    const bool known = (marker >= 0xC0 && marker <= 0xCF) || marker == 0xDB || marker == 0xDC ||
                       marker == 0xDD || marker == 0xFE || (marker >= 0xE0 && marker <= 0xEF);
    if (!known) {
      throw Error(ErrorCode::kInvalidInput, "the JPEG is corrupt (an unknown marker)");
    }
    need(b, at + 2, "JPEG");
    const std::size_t length = be16(b, at);
    if (is_jpeg_frame_marker(marker)) {
      need(b, at + 7, "JPEG");
      return {ImageFormat::kJpeg, be16(b, at + 5), be16(b, at + 3)};
    }
    if (length < 2)
      throw Error(ErrorCode::kInvalidInput, "the JPEG is corrupt (bad segment length)");
    at += length;
  }
}

// Entropy-coded data stuffs every 0xFF with 0x00, so an end-of-image marker after the last
// start-of-scan exists exactly when the file is complete.
bool jpeg_is_complete(std::string_view b) {
  const std::size_t scan = b.rfind("\xFF\xDA");
  return scan != std::string_view::npos && b.find("\xFF\xD9", scan) != std::string_view::npos;
}

ImageHeader bmp_header(std::string_view b) {
  need(b, 26, "BMP");
  const std::uint32_t info_size = le32(b, 14);
  if (info_size == 12) return {ImageFormat::kBmp, le16(b, 18), le16(b, 20)};
  const auto height = static_cast<std::int32_t>(le32(b, 22));
  return {ImageFormat::kBmp, static_cast<std::int32_t>(le32(b, 18)),
          height < 0 ? -static_cast<long long>(height) : height};
}

ImageHeader webp_header(std::string_view b) {
  need(b, 30, "WebP");
  const std::string_view chunk = b.substr(12, 4);
  if (chunk == "VP8 ") return {ImageFormat::kWebp, le16(b, 26) & 0x3FFF, le16(b, 28) & 0x3FFF};
  if (chunk == "VP8L") {
    const std::uint32_t bits = le32(b, 21);
    return {ImageFormat::kWebp, (bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1};
  }
  if (chunk == "VP8X") return {ImageFormat::kWebp, le24(b, 24) + 1LL, le24(b, 27) + 1LL};
  throw Error(ErrorCode::kInvalidInput, "the WebP has an unknown first chunk");
}

// True when the bytes end inside `signature`: a cut file, not a foreign format.
bool cut_inside(std::string_view b, std::string_view signature) {
  return b.size() < signature.size() && signature.substr(0, b.size()) == b;
}

}  // namespace

const char* to_string(ImageFormat format) {
  switch (format) {
    case ImageFormat::kJpeg:
      return "jpeg";
    case ImageFormat::kPng:
      return "png";
    case ImageFormat::kBmp:
      return "bmp";
    case ImageFormat::kWebp:
      return "webp";
  }
  return "";
}

ImageHeader read_image_header(std::string_view b) {
  if (b.empty()) throw Error(ErrorCode::kInvalidInput, "the image is empty");
  if (b.substr(0, 8) == "\x89PNG\r\n\x1A\n") return png_header(b);
  if (b.size() >= 3 && b.substr(0, 3) == "\xFF\xD8\xFF") return jpeg_header(b);
  if (b.substr(0, 2) == "BM") return bmp_header(b);
  if (b.size() >= 12 && b.substr(0, 4) == "RIFF" && b.substr(8, 4) == "WEBP") return webp_header(b);
  if (cut_inside(b, "\x89PNG\r\n\x1A\n")) truncated("PNG");
  if (cut_inside(b, "\xFF\xD8\xFF")) truncated("JPEG");
  if (b.size() >= 4 && b.size() < 12 && b.substr(0, 4) == "RIFF" &&
      (b.size() <= 8 || cut_inside(b.substr(8), "WEBP"))) {
    truncated("WebP");
  }
  throw Error(ErrorCode::kUnsupportedMedia,
              "not an image this server reads: send JPEG, PNG, BMP or WebP");
}

cv::Mat decode_image(std::string_view bytes, std::size_t max_pixels,
                     std::optional<std::string>* damage) {
  const ImageHeader header = read_image_header(bytes);
  if (header.width <= 0 || header.height <= 0) {
    throw Error(ErrorCode::kInvalidInput, "the image declares a zero size");
  }
  const auto pixels = static_cast<unsigned long long>(header.width) *
                      static_cast<unsigned long long>(header.height);
  if (pixels > max_pixels) {
    throw Error(ErrorCode::kTooLarge, "the image declares " + std::to_string(header.width) + "x" +
                                          std::to_string(header.height) +
                                          " pixels, over the limit of " +
                                          std::to_string(max_pixels) + " (--max-image-pixels)");
  }
  if (header.width > kMaxImageSide || header.height > kMaxImageSide) {
    throw Error(ErrorCode::kTooLarge, "the image declares " + std::to_string(header.width) + "x" +
                                          std::to_string(header.height) +
                                          " pixels; this server reads at most " +
                                          std::to_string(kMaxImageSide) + " pixels on a side");
  }
  if (header.format == ImageFormat::kJpeg) {
    if (!jpeg_is_complete(bytes)) truncated("JPEG");
    // Ourselves, not with imdecode: it decodes damaged entropy-coded data to grey or smeared
    // blocks without a word, and libjpeg's warnings are the only sign.
    JpegImage jpeg = decode_jpeg(bytes);
    if (jpeg.warnings > 0 && damage) {
      *damage = "the JPEG decoded with " + std::to_string(jpeg.warnings) + " error" +
                (jpeg.warnings == 1 ? "" : "s") + " in its data (libjpeg: " + jpeg.first_warning +
                "): parts of the picture may be wrong, and so may this answer";
    }
    return std::move(jpeg.bgr);
  }
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    image = cv::imdecode(buffer, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw opencv_failure(std::string("decoding the ") + to_string(header.format) + " image", e,
                         ErrorCode::kInvalidInput);
  }
  if (image.empty()) {
    throw Error(ErrorCode::kInvalidInput,
                std::string("the ") + to_string(header.format) + " image is corrupt or truncated");
  }
  return image;
}

bool is_jpeg_frame_marker(std::uint8_t marker) {
  // SOF0..SOF15, except DHT (C4), JPG (C8) and DAC (CC), which share the range.
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

}  // namespace grasp
