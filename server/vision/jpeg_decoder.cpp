#include "jpeg_decoder.h"

// jpeglib.h needs FILE and size_t declared before it.
#include <cstdio>
// clang-format off
#include <jpeglib.h>
// clang-format on

#include <csetjmp>
#include <cstdint>
#include <opencv2/core.hpp>

#include "error.h"

namespace grasp {
namespace {

// libjpeg reports a fatal error by calling error_exit, which must not return: it jumps back to
// the setjmp in the function that called libjpeg. Warnings (corrupt data decoded past) are
// counted, and the first one kept, instead of printed to stderr.
struct ErrorManager {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char first_warning[JMSG_LENGTH_MAX];
  char fatal[JMSG_LENGTH_MAX];
};

void on_error(j_common_ptr cinfo) {
  auto* manager = reinterpret_cast<ErrorManager*>(cinfo->err);
  cinfo->err->format_message(cinfo, manager->fatal);
  std::longjmp(manager->jump, 1);
}

void on_message(j_common_ptr cinfo, int level) {
  if (level >= 0) return;  // trace messages
  auto* manager = reinterpret_cast<ErrorManager*>(cinfo->err);
  if (cinfo->err->num_warnings++ == 0) cinfo->err->format_message(cinfo, manager->first_warning);
}

// The steps that may jump: no object with a destructor lives in their frames, so a longjmp out
// of libjpeg skips none. Each returns false after a fatal error.
bool read_header(jpeg_decompress_struct* cinfo, ErrorManager* errors, const unsigned char* data,
                 unsigned long size) {
  if (setjmp(errors->jump)) return false;
  jpeg_mem_src(cinfo, data, size);
  jpeg_save_markers(cinfo, JPEG_APP0 + 1, 0xFFFF);  // EXIF, for the orientation
  jpeg_read_header(cinfo, TRUE);
  // As imdecode: CMYK and YCCK files come out as CMYK, every other one as BGR (libjpeg-turbo
  // expands greyscale).
  cinfo->out_color_space = cinfo->num_components == 4 ? JCS_CMYK : JCS_EXT_BGR;
  return true;
}

bool read_pixels(jpeg_decompress_struct* cinfo, ErrorManager* errors, unsigned char* pixels,
                 std::size_t row_bytes, JSAMPROW row) {
  if (setjmp(errors->jump)) return false;
  jpeg_start_decompress(cinfo);
  while (cinfo->output_scanline < cinfo->output_height) {
    JSAMPROW target = row ? row : pixels + cinfo->output_scanline * row_bytes;
    const JDIMENSION y = cinfo->output_scanline;
    if (jpeg_read_scanlines(cinfo, &target, 1) != 1) break;
    if (row) {
      // Inverted CMYK (as Adobe writes it) to BGR, by OpenCV's formula.
      unsigned char* out = pixels + y * row_bytes;
      for (JDIMENSION x = 0; x < cinfo->output_width; ++x) {
        const int k = row[4 * x + 3];
        out[3 * x + 2] = static_cast<unsigned char>(k - ((255 - row[4 * x]) * k >> 8));
        out[3 * x + 1] = static_cast<unsigned char>(k - ((255 - row[4 * x + 1]) * k >> 8));
        out[3 * x + 0] = static_cast<unsigned char>(k - ((255 - row[4 * x + 2]) * k >> 8));
      }
    }
  }
  jpeg_finish_decompress(cinfo);
  return true;
}

std::uint32_t read16(std::string_view b, std::size_t at, bool little) {
  const auto lo = static_cast<std::uint8_t>(b[at + (little ? 0 : 1)]);
  const auto hi = static_cast<std::uint8_t>(b[at + (little ? 1 : 0)]);
  return lo | (hi << 8);
}

std::uint32_t read32(std::string_view b, std::size_t at, bool little) {
  return little ? read16(b, at, true) | (read16(b, at + 2, true) << 16)
                : (read16(b, at, false) << 16) | read16(b, at + 2, false);
}

// As imdecode turns an image to its EXIF orientation.
cv::Mat oriented(cv::Mat image, int orientation) {
  cv::Mat out;
  switch (orientation) {
    case 2:
      cv::flip(image, out, 1);
      return out;
    case 3:
      cv::flip(image, out, -1);
      return out;
    case 4:
      cv::flip(image, out, 0);
      return out;
    case 5:
      cv::transpose(image, out);
      return out;
    case 6:
      cv::transpose(image, out);
      cv::flip(out, out, 1);
      return out;
    case 7:
      cv::transpose(image, out);
      cv::flip(out, out, -1);
      return out;
    case 8:
      cv::transpose(image, out);
      cv::flip(out, out, 0);
      return out;
    default:
      return image;
  }
}

// Releases libjpeg's memory however decoding ended.
struct Decompressor {
  jpeg_decompress_struct cinfo{};
  ~Decompressor() { jpeg_destroy_decompress(&cinfo); }
};

}  // namespace

int exif_orientation(std::string_view app1) {
  // "Exif\0\0", then a TIFF header: byte order, 42, the offset of IFD0 from the TIFF header.
  if (app1.size() < 14 || app1.substr(0, 6) != std::string_view("Exif\0\0", 6)) return 1;
  const std::string_view tiff = app1.substr(6);
  const bool little = tiff.substr(0, 2) == "II";
  if (!little && tiff.substr(0, 2) != "MM") return 1;
  if (read16(tiff, 2, little) != 42) return 1;
  const std::size_t ifd = read32(tiff, 4, little);
  if (ifd + 2 > tiff.size()) return 1;
  const std::size_t entries = read16(tiff, ifd, little);
  for (std::size_t i = 0; i < entries; ++i) {
    const std::size_t entry = ifd + 2 + 12 * i;
    if (entry + 12 > tiff.size()) return 1;
    if (read16(tiff, entry, little) != 0x0112) continue;  // Orientation, a SHORT
    const std::uint32_t value = read16(tiff, entry + 8, little);
    return value >= 1 && value <= 8 ? static_cast<int>(value) : 1;
  }
  return 1;
}

JpegImage decode_jpeg(std::string_view bytes) {
  Decompressor decompressor;
  jpeg_decompress_struct* cinfo = &decompressor.cinfo;
  ErrorManager errors{};
  cinfo->err = jpeg_std_error(&errors.pub);
  errors.pub.error_exit = on_error;
  errors.pub.emit_message = on_message;
  jpeg_create_decompress(cinfo);
  const auto fatal = [&errors] {
    throw Error(ErrorCode::kInvalidInput,
                std::string("the JPEG is corrupt (libjpeg: ") + errors.fatal + ")");
  };
  if (!read_header(cinfo, &errors, reinterpret_cast<const unsigned char*>(bytes.data()),
                   static_cast<unsigned long>(bytes.size()))) {
    fatal();
  }
  // Saved markers live in libjpeg's image pool, which finishing the decompression frees.
  int orientation = 1;
  for (jpeg_saved_marker_ptr marker = cinfo->marker_list; marker; marker = marker->next) {
    const std::string_view app1(reinterpret_cast<const char*>(marker->data), marker->data_length);
    if (marker->marker == JPEG_APP0 + 1 && app1.substr(0, 6) == std::string_view("Exif\0\0", 6)) {
      orientation = exif_orientation(app1);
      break;
    }
  }
  JpegImage out;
  out.bgr.create(static_cast<int>(cinfo->image_height), static_cast<int>(cinfo->image_width),
                 CV_8UC3);
  std::vector<unsigned char> cmyk(cinfo->num_components == 4 ? 4 * cinfo->image_width : 0);
  if (!read_pixels(cinfo, &errors, out.bgr.data, out.bgr.step[0],
                   cmyk.empty() ? nullptr : cmyk.data())) {
    fatal();
  }
  out.warnings = static_cast<int>(errors.pub.num_warnings);
  out.first_warning = errors.first_warning;
  out.bgr = oriented(out.bgr, orientation);
  return out;
}

}  // namespace grasp
