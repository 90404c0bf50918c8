#include "image_decoder.h"

#include <gtest/gtest.h>
#include <zlib.h>

// jpeglib.h needs FILE and size_t declared before it.
#include <cstdio>
// clang-format off
#include <jpeglib.h>
// clang-format on

#include <chrono>
#include <opencv2/imgproc.hpp>

#include "expect_error.h"
#include "test_images.h"

namespace grasp {
namespace {

using test::encode;
using test::solid;

constexpr std::size_t kLimit = 40'000'000;

std::string png_of(const cv::Mat& image) { return encode(image, ".png"); }

// A PNG assembled chunk by chunk with test::png_chunk, holding real pixel rows: proof that the
// chunk builder the bomb uses writes files a decoder accepts.
std::string hand_made_png(int width, int height, unsigned char r, unsigned char g,
                          unsigned char b) {
  std::string raw;
  for (int y = 0; y < height; ++y) {
    raw.push_back('\0');  // filter type: none
    for (int x = 0; x < width; ++x)
      raw += {static_cast<char>(r), static_cast<char>(g), static_cast<char>(b)};
  }
  uLongf size = compressBound(raw.size());
  std::string deflated(size, '\0');
  compress(reinterpret_cast<Bytef*>(deflated.data()), &size,
           reinterpret_cast<const Bytef*>(raw.data()), raw.size());
  deflated.resize(size);
  const std::string ihdr =
      test::be32(width) + test::be32(height) + std::string("\x08\x02\x00\x00\x00", 5);
  return "\x89PNG\r\n\x1A\n" + test::png_chunk("IHDR", ihdr) + test::png_chunk("IDAT", deflated) +
         test::png_chunk("IEND", "");
}

TEST(TestPng, TheHandMadeChunksDecode) {
  const cv::Mat image = decode_image(hand_made_png(3, 2, 255, 0, 0), kLimit);
  ASSERT_EQ(image.size(), cv::Size(3, 2));
  EXPECT_EQ(image.at<cv::Vec3b>(1, 2), cv::Vec3b(0, 0, 255));  // BGR
}

TEST(ReadImageHeader, ReadsFormatAndSizeOfEachFormat) {
  const cv::Mat image = solid(40, 30, test::kGreen);
  const struct {
    std::string bytes;
    ImageFormat format;
  } cases[] = {
      {encode(image, ".png"), ImageFormat::kPng},
      {encode(image, ".jpg"), ImageFormat::kJpeg},
      {encode(image, ".bmp"), ImageFormat::kBmp},
      {encode(image, ".webp", {cv::IMWRITE_WEBP_QUALITY, 80}), ImageFormat::kWebp},   // VP8
      {encode(image, ".webp", {cv::IMWRITE_WEBP_QUALITY, 101}), ImageFormat::kWebp},  // VP8L
  };
  for (const auto& c : cases) {
    ASSERT_FALSE(c.bytes.empty());
    const ImageHeader header = read_image_header(c.bytes);
    EXPECT_EQ(header.format, c.format) << to_string(c.format);
    EXPECT_EQ(header.width, 40) << to_string(c.format);
    EXPECT_EQ(header.height, 30) << to_string(c.format);
  }
  EXPECT_EQ(encode(image, ".webp", {cv::IMWRITE_WEBP_QUALITY, 101}).substr(12, 4), "VP8L");
}

TEST(ReadImageHeader, ReadsAnExtendedWebpCanvas) {
  // RIFF, size, WEBP, VP8X, chunk size 10, flags, 3 reserved bytes, width-1 and height-1 in 24
  // bits.
  std::string webp = "RIFF" + std::string("\x16\x00\x00\x00", 4) + "WEBPVP8X" +
                     std::string("\x0A\x00\x00\x00", 4) + std::string(4, '\0') +
                     std::string("\x4F\xC3\x00", 3) + std::string("\x1F\x00\x00", 3);
  const ImageHeader header = read_image_header(webp);
  EXPECT_EQ(header.format, ImageFormat::kWebp);
  EXPECT_EQ(header.width, 50000);
  EXPECT_EQ(header.height, 32);
}

TEST(ReadImageHeader, ReadsATopDownBmp) {
  std::string bmp = encode(solid(40, 30, test::kBlue), ".bmp");
  // Height -30 marks rows stored top to bottom.
  const std::int32_t negative = -30;
  for (int i = 0; i < 4; ++i) bmp[22 + i] = static_cast<char>((negative >> (8 * i)) & 0xFF);
  EXPECT_EQ(read_image_header(bmp).height, 30);
}

TEST(ReadImageHeader, SkipsJpegSegmentsBeforeTheFrame) {
  std::string jpeg = encode(solid(40, 30, test::kRed), ".jpg");
  // An APP1 segment (as EXIF writes) between SOI and the rest.
  const std::string app1 = std::string("\xFF\xE1\x00\x08", 4) + std::string("Exif\0\0", 6);
  jpeg.insert(2, app1);
  const ImageHeader header = read_image_header(jpeg);
  EXPECT_EQ(header.width, 40);
  EXPECT_EQ(header.height, 30);
  EXPECT_EQ(decode_image(jpeg, kLimit).size(), cv::Size(40, 30));
}

TEST(DecodeImage, DecodesEachFormatToBgr) {
  const cv::Mat image = solid(16, 8, test::kRed);
  for (const std::string extension : {".png", ".bmp", ".webp"}) {
    const std::vector<int> params =
        extension == ".webp" ? std::vector<int>{cv::IMWRITE_WEBP_QUALITY, 101} : std::vector<int>{};
    const cv::Mat decoded = decode_image(encode(image, extension, params), kLimit);
    ASSERT_EQ(decoded.type(), CV_8UC3) << extension;
    ASSERT_EQ(decoded.size(), image.size()) << extension;
    EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0.0) << extension;
  }
  const cv::Mat jpeg = decode_image(encode(image, ".jpg"), kLimit);
  EXPECT_LE(cv::norm(jpeg, image, cv::NORM_INF), 8.0);
}

TEST(DecodeImage, EmptyIsInvalidInput) {
  EXPECT_GRASP_ERROR(decode_image("", kLimit), ErrorCode::kInvalidInput, "empty");
}

TEST(DecodeImage, NonImagesAreUnsupportedMedia) {
  for (const std::string& bytes :
       {std::string("hello, this is text"), std::string("GIF89a\x01\x00\x01\x00", 10),
        std::string("%PDF-1.4"), std::string("\x00", 1), std::string("B")}) {
    EXPECT_GRASP_ERROR(decode_image(bytes, kLimit), ErrorCode::kUnsupportedMedia,
                       "JPEG, PNG, BMP or WebP");
  }
}

TEST(DecodeImage, TruncatedFilesOfEveryFormatAreInvalidInput) {
  const cv::Mat image = solid(64, 48, test::kBlue);
  const struct {
    std::string name;
    std::string bytes;
  } files[] = {
      {"png", encode(image, ".png")},
      {"jpeg", encode(image, ".jpg")},
      {"bmp", encode(image, ".bmp")},
      {"webp", encode(image, ".webp", {cv::IMWRITE_WEBP_QUALITY, 80})},
  };
  for (const auto& file : files) {
    for (const std::size_t keep : {std::size_t{5}, std::size_t{10}, std::size_t{28},
                                   file.bytes.size() / 2, file.bytes.size() - 2}) {
      SCOPED_TRACE(file.name + " cut to " + std::to_string(keep) + " bytes");
      EXPECT_GRASP_ERROR(decode_image(file.bytes.substr(0, keep), kLimit), ErrorCode::kInvalidInput,
                         "");
    }
  }
}

TEST(DecodeImage, TruncatedHeadersNameTheFormat) {
  EXPECT_GRASP_ERROR(decode_image(std::string("\x89PNG\r\n\x1A\n\0\0", 10), kLimit),
                     ErrorCode::kInvalidInput, "PNG image is truncated");
  EXPECT_GRASP_ERROR(decode_image(std::string("\xFF\xD8\xFF", 3), kLimit), ErrorCode::kInvalidInput,
                     "JPEG image is truncated");
  EXPECT_GRASP_ERROR(decode_image("BM1234", kLimit), ErrorCode::kInvalidInput,
                     "BMP image is truncated");
  // Cut inside the signature itself.
  EXPECT_GRASP_ERROR(decode_image("\x89PN", kLimit), ErrorCode::kInvalidInput,
                     "PNG image is truncated");
  EXPECT_GRASP_ERROR(decode_image("\xFF\xD8", kLimit), ErrorCode::kInvalidInput,
                     "JPEG image is truncated");
  EXPECT_GRASP_ERROR(decode_image(std::string("RIFF\x10\0\0\0WE", 10), kLimit),
                     ErrorCode::kInvalidInput, "WebP image is truncated");
}

TEST(DecodeImage, CorruptFilesAreInvalidInput) {
  std::string png = png_of(solid(64, 48, test::kGreen));
  for (std::size_t i = 45; i < 60 && i < png.size(); ++i) png[i] = static_cast<char>(~png[i]);
  EXPECT_GRASP_ERROR(decode_image(png, kLimit), ErrorCode::kInvalidInput, "png");

  // A JPEG whose first segment is garbage.
  EXPECT_GRASP_ERROR(
      decode_image(std::string("\xFF\xD8\xFF\xE0", 4) + std::string(40, 'x'), kLimit),
      ErrorCode::kInvalidInput, "");
  // A JPEG with no frame header before the scan.
  EXPECT_GRASP_ERROR(decode_image(std::string("\xFF\xD8\xFF\xDA\x00\x02\xFF\xD9", 8), kLimit),
                     ErrorCode::kInvalidInput, "no frame header");
  // A PNG whose first chunk is not IHDR.
  std::string no_ihdr = png_of(solid(4, 4, test::kGreen));
  no_ihdr.replace(12, 4, "IHDX");
  EXPECT_GRASP_ERROR(decode_image(no_ihdr, kLimit), ErrorCode::kInvalidInput, "IHDR");
}

TEST(DecodeImage, AZeroSizeIsInvalidInput) {
  EXPECT_GRASP_ERROR(decode_image(test::png_declaring(0, 10), kLimit), ErrorCode::kInvalidInput,
                     "zero size");
}

TEST(DecodeImage, ADecompressionBombIsRefusedBeforeItIsAllocated) {
  const std::string bomb = test::png_declaring(50000, 50000);
  ASSERT_LT(bomb.size(), 100u);
  EXPECT_EQ(read_image_header(bomb).width, 50000);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_GRASP_ERROR(decode_image(bomb, kLimit), ErrorCode::kTooLarge, "50000x50000");
  // Allocating and filling 7.5 GB would take seconds; the refusal is immediate.
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(200));
  // The same file at a size under the limit gets past the check and fails on its missing data,
  // so it is the declared size alone that was refused.
  EXPECT_GRASP_ERROR(decode_image(test::png_declaring(4, 4), kLimit), ErrorCode::kInvalidInput,
                     "corrupt or truncated");
}

// libjpeg reads 0xFF 0x00 between segments as no marker and skips it (jdmarker.c next_marker);
// the header check read it as a segment with a length, stepped over a real frame header of
// 30000x30000 and trusted a 16x16 one after the end: 688 bytes made a 2.8 GB decode. The check
// now finds the frame header libjpeg decodes, and junk and fill bytes are skipped as it skips them.
TEST(DecodeImage, TheJpegFrameCheckedIsTheFrameLibjpegDecodes) {
  const std::string real = encode(solid(40, 30, test::kRed), ".jpg");
  ASSERT_EQ(read_image_header(real).width, 40);
  std::string hidden = real.substr(2);  // its segments, the scan and the end
  const std::size_t sof = hidden.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  hidden[sof + 5] = '\x75';  // height 30000 (0x7530)
  hidden[sof + 6] = '\x30';
  hidden[sof + 7] = '\x75';  // width 30000
  hidden[sof + 8] = '\x30';
  const std::size_t length = 2 + hidden.size();
  const std::string fake_sof("\xFF\xC0\x00\x0B\x08\x00\x10\x00\x10\x01\x01\x11\x00", 13);
  const std::string bomb = std::string("\xFF\xD8\xFF\x00", 4) + static_cast<char>(length >> 8) +
                           static_cast<char>(length & 0xFF) + hidden + fake_sof;
  EXPECT_EQ(read_image_header(bomb).width, 30000);
  EXPECT_EQ(read_image_header(bomb).height, 30000);
  EXPECT_GRASP_ERROR(decode_image(bomb, kLimit), ErrorCode::kTooLarge, "30000x30000");

  // Junk bytes and fill after a segment are stepped over to the frame header, as libjpeg does.
  std::string padded = real;
  const std::size_t first_end =
      4 + ((static_cast<unsigned char>(real[4]) << 8) | static_cast<unsigned char>(real[5]));
  padded.insert(first_end, std::string("junk\xFF\xFF\xFF\x00\x00", 9));
  EXPECT_EQ(read_image_header(padded).width, 40);
  EXPECT_EQ(decode_image(padded, kLimit).cols, 40);
  // What libjpeg refuses is refused: a second start, a marker it does not know.
  EXPECT_GRASP_ERROR(read_image_header(std::string("\xFF\xD8\xFF\xD8", 4) + real.substr(2)),
                     ErrorCode::kInvalidInput, "second start");
  EXPECT_GRASP_ERROR(
      read_image_header(std::string("\xFF\xD8\xFF\xF1\x00\x04xx", 8) + real.substr(2)),
      ErrorCode::kInvalidInput, "unknown marker");
}

TEST(DecodeImage, TheLimitCountsPixelsOfEveryFormat) {
  const cv::Mat image = solid(40, 30, test::kRed);
  for (const std::string extension : {".png", ".jpg", ".bmp", ".webp"}) {
    const std::string bytes = encode(image, extension);
    EXPECT_EQ(decode_image(bytes, 1200).cols, 40) << extension;
    EXPECT_GRASP_ERROR(decode_image(bytes, 1199), ErrorCode::kTooLarge, "40x30");
  }
}

TEST(DecodeImage, ASideOf32767PixelsOrMoreIsTooLargeFromTheHeader) {
  // Under the pixel limit, but OpenCV's warps (16-bit coordinates) assert on such sides.
  EXPECT_GRASP_ERROR(decode_image(test::png_declaring(32767, 4), kLimit), ErrorCode::kTooLarge,
                     "32767x4");
  EXPECT_GRASP_ERROR(decode_image(test::png_declaring(4, 40000), kLimit), ErrorCode::kTooLarge,
                     "at most 32766 pixels on a side");
  // The declared size is refused, not the missing data: one pixel less gets to the decoder.
  EXPECT_GRASP_ERROR(decode_image(test::png_declaring(32766, 4), kLimit), ErrorCode::kInvalidInput,
                     "corrupt or truncated");
  EXPECT_EQ(decode_image(encode(solid(32766, 2, test::kRed), ".png"), kLimit).cols, 32766);
}

// A photo-like JPEG: a gradient with noise, so its entropy-coded data is dense.
std::string textured_jpeg(int width = 160, int height = 120,
                          const std::vector<int>& params = {cv::IMWRITE_JPEG_QUALITY, 90}) {
  cv::Mat image(height, width, CV_8UC3);
  cv::RNG rng(7);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(x + rng.uniform(0, 40)),
                    static_cast<uchar>(y + rng.uniform(0, 40)), static_cast<uchar>(x ^ y));
    }
  }
  return encode(image, ".jpg", params);
}

// Bytes in the middle of the scan overwritten, as a flaky upload or a disk error leaves them;
// no 0xFF is written, so no marker is made up.
std::string with_corrupt_scan(std::string jpeg) {
  const std::size_t scan = jpeg.rfind("\xFF\xDA");
  const std::size_t middle = scan + (jpeg.size() - scan) / 2;
  for (std::size_t i = middle; i < middle + 64; ++i) jpeg[i] = static_cast<char>(0x5A ^ (i & 0x7F));
  return jpeg;
}

TEST(DecodeImage, AJpegWithCorruptScanDataDecodesAndSaysSo) {
  const std::string clean = textured_jpeg();
  std::optional<std::string> damage;
  decode_image(clean, kLimit, &damage);
  EXPECT_FALSE(damage.has_value()) << *damage;

  const std::string corrupt = with_corrupt_scan(clean);
  // What imdecode makes of it: a picture, and no sign that anything was wrong.
  ASSERT_FALSE(
      cv::imdecode(std::vector<uchar>(corrupt.begin(), corrupt.end()), cv::IMREAD_COLOR).empty());
  const cv::Mat image = decode_image(corrupt, kLimit, &damage);
  EXPECT_EQ(image.size(), cv::Size(160, 120));
  ASSERT_TRUE(damage.has_value());
  EXPECT_NE(damage->find("the JPEG decoded with "), std::string::npos) << *damage;
  EXPECT_NE(damage->find("(libjpeg: Corrupt JPEG data"), std::string::npos) << *damage;
}

TEST(DecodeImage, AStructurallyBrokenJpegIsInvalidInputNamingWhy) {
  std::string jpeg = textured_jpeg();
  const std::size_t sof = jpeg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  jpeg[sof + 9] = '\x07';  // seven components: no decoder takes that
  EXPECT_GRASP_ERROR(decode_image(jpeg, kLimit), ErrorCode::kInvalidInput, "the JPEG is corrupt");
}

// An APP1 EXIF segment holding only an Orientation tag, big-endian.
std::string with_orientation(const std::string& jpeg, int orientation) {
  std::string tiff = std::string("MM\0\x2a\0\0\0\x08", 8) + std::string("\0\x01", 2) +
                     std::string("\x01\x12\0\x03\0\0\0\x01", 8) +
                     std::string{'\0', static_cast<char>(orientation), '\0', '\0'} +
                     std::string(4, '\0');
  const std::string payload = std::string("Exif\0\0", 6) + tiff;
  const std::size_t length = payload.size() + 2;
  const std::string app1 = std::string("\xFF\xE1", 2) + static_cast<char>(length >> 8) +
                           static_cast<char>(length & 0xFF) + payload;
  return jpeg.substr(0, 2) + app1 + jpeg.substr(2);
}

// libjpeg as OpenCV drives it, writing CMYK (which OpenCV's encoder cannot).
std::string cmyk_jpeg(int width, int height) {
  jpeg_compress_struct cinfo{};
  jpeg_error_mgr errors{};
  cinfo.err = jpeg_std_error(&errors);
  jpeg_create_compress(&cinfo);
  unsigned char* out = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&cinfo, &out, &size);
  cinfo.image_width = static_cast<JDIMENSION>(width);
  cinfo.image_height = static_cast<JDIMENSION>(height);
  cinfo.input_components = 4;
  cinfo.in_color_space = JCS_CMYK;
  jpeg_set_defaults(&cinfo);
  jpeg_start_compress(&cinfo, TRUE);
  std::vector<unsigned char> row(4 * static_cast<std::size_t>(width));
  while (cinfo.next_scanline < cinfo.image_height) {
    for (int x = 0; x < width; ++x) {
      row[4 * x] = static_cast<unsigned char>(x * 4);
      row[4 * x + 1] = static_cast<unsigned char>(cinfo.next_scanline * 4);
      row[4 * x + 2] = 128;
      row[4 * x + 3] = static_cast<unsigned char>(255 - x);
    }
    JSAMPROW pointer = row.data();
    jpeg_write_scanlines(&cinfo, &pointer, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::string bytes(reinterpret_cast<char*>(out), size);
  std::free(out);
  return bytes;
}

// Decoding JPEG ourselves changes no pixel: the same as imdecode for baseline, progressive,
// restart intervals, greyscale, CMYK and every EXIF orientation.
TEST(DecodeImage, DecodesJpegPixelForPixelAsImdecodeDoes) {
  cv::Mat grey;
  cv::cvtColor(test::solid(64, 48, test::kBlue), grey, cv::COLOR_BGR2GRAY);
  grey.at<uchar>(10, 10) = 255;
  std::vector<std::pair<std::string, std::string>> files = {
      {"baseline", textured_jpeg(97, 61)},
      {"progressive", textured_jpeg(97, 61, {cv::IMWRITE_JPEG_PROGRESSIVE, 1})},
      {"restart intervals", textured_jpeg(97, 61, {cv::IMWRITE_JPEG_RST_INTERVAL, 2})},
      {"greyscale", encode(grey, ".jpg")},
      {"cmyk", cmyk_jpeg(40, 30)},
  };
  for (int orientation = 1; orientation <= 8; ++orientation) {
    files.push_back({"orientation " + std::to_string(orientation),
                     with_orientation(textured_jpeg(33, 20), orientation)});
  }
  for (const auto& [name, bytes] : files) {
    SCOPED_TRACE(name);
    const cv::Mat expected =
        cv::imdecode(std::vector<uchar>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
    ASSERT_FALSE(expected.empty());
    const cv::Mat ours = decode_image(bytes, kLimit);
    ASSERT_EQ(ours.type(), CV_8UC3);
    ASSERT_EQ(ours.size(), expected.size());
    EXPECT_EQ(cv::norm(ours, expected, cv::NORM_INF), 0.0);
  }
  // The tag was read: orientation 6 (turned a quarter) swaps the sides.
  EXPECT_EQ(decode_image(with_orientation(textured_jpeg(33, 20), 6), kLimit).size(),
            cv::Size(20, 33));
}

TEST(DecodeImage, AJpegDeclaringAHugeFrameIsTooLarge) {
  std::string jpeg = encode(solid(40, 30, test::kRed), ".jpg");
  const std::size_t sof = jpeg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  jpeg[sof + 5] = jpeg[sof + 7] = static_cast<char>(0xEA);  // height and width 0xEA.. = 60000+
  jpeg[sof + 6] = jpeg[sof + 8] = static_cast<char>(0x60);
  EXPECT_GRASP_ERROR(decode_image(jpeg, kLimit), ErrorCode::kTooLarge, "over the limit");
}

}  // namespace
}  // namespace grasp
