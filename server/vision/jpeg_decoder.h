#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace grasp {

// A JPEG decoded by libjpeg as cv::imdecode decodes it (8-bit BGR, CMYK converted, EXIF
// orientation applied), with the warnings imdecode hides: a JPEG whose entropy-coded data is
// damaged decodes to grey or smeared blocks, and libjpeg says so only as warnings.
struct JpegImage {
  cv::Mat bgr;
  int warnings = 0;           // libjpeg's warnings: corrupt data it decoded past
  std::string first_warning;  // its text, e.g. "Corrupt JPEG data: premature end of data segment"
};

// invalid_input, with libjpeg's message, when the file cannot be decoded at all.
JpegImage decode_jpeg(std::string_view bytes);

// The EXIF orientation (1 to 8) of an APP1 "Exif" payload, or 1 when it names none.
int exif_orientation(std::string_view app1);

}  // namespace grasp
