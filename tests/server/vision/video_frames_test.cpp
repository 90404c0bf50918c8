#include "video_frames.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "error.h"
#include "jpeg_frames.h"
#include "temp_dir.h"
#include "test_videos.h"

namespace grasp {
namespace {

// Frames that differ (a bar moving right) so that a codec cannot collapse them.
std::vector<cv::Mat> bars(int count, cv::Size size = {160, 120}) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < count; ++i) {
    cv::Mat frame(size, CV_8UC3, cv::Scalar(40, 80, 120));
    cv::rectangle(frame, cv::Rect(4 * i % size.width, 10, 12, 60), cv::Scalar(250, 250, 250), -1);
    out.push_back(frame);
  }
  return out;
}

ErrorCode code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no error";
  return ErrorCode::kInternal;
}

std::string write_bytes(const test::TempDir& dir, const std::string& name,
                        const std::string& bytes) {
  const std::string path = dir.file(name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(VideoContainer, NamesTheContainersItReads) {
  EXPECT_EQ(video_container(std::string("\0\0\0\x20"
                                        "ftypisom",
                                        12)),
            "MP4/QuickTime");
  EXPECT_EQ(video_container("\x1A\x45\xDF\xA3\x01"), "WebM/Matroska");
  EXPECT_EQ(video_container(std::string("RIFF\x10\0\0\0AVI LIST", 16)), "AVI");
  EXPECT_EQ(video_container(std::string("RIFF\x10\0\0\0WAVEfmt ", 16)), std::nullopt);
  EXPECT_EQ(video_container("OggS\0"), "Ogg");
  EXPECT_EQ(video_container("\xFF\xD8\xFF\xE0"), std::nullopt);  // a JPEG
  EXPECT_EQ(video_container("#EXTM3U\n"), std::nullopt);         // a playlist naming other files
  EXPECT_EQ(video_container(""), std::nullopt);
}

TEST(Sampled, KeepsEveryFrameWithoutARateAndEveryThirdAtATenthOf30) {
  for (std::size_t i = 0; i < 10; ++i) EXPECT_TRUE(sampled(i, 30.0, 0.0));
  for (std::size_t i = 0; i < 10; ++i) EXPECT_TRUE(sampled(i, 30.0, 60.0));
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < 10; ++i) {
    if (sampled(i, 30.0, 10.0)) kept.push_back(i);
  }
  EXPECT_EQ(kept, (std::vector<std::size_t>{0, 3, 6, 9}));
  std::size_t at_seven = 0;
  for (std::size_t i = 0; i < 300; ++i) at_seven += sampled(i, 30.0, 7.0) ? 1 : 0;
  EXPECT_EQ(at_seven, 70u);  // 10 s at 7 fps
}

class VideoFramesTest : public ::testing::Test {
 protected:
  std::string clip(const std::string& name, int frames, double fps, const std::string& fourcc,
                   cv::Size size = {160, 120}) {
    const std::string path = dir_.file(name);
    if (!test::write_video(path, bars(frames, size), fps, fourcc)) return "";
    return path;
  }
  test::TempDir dir_;
};

TEST_F(VideoFramesTest, ReadsAnMjpegAviWithItsRateSizeAndTimes) {
  const std::string path = clip("clip.avi", 12, 24.0, "MJPG");
  ASSERT_FALSE(path.empty()) << "OpenCV's FFmpeg could not write MJPG AVI";
  VideoInput input;
  input.path = path;
  VideoFrames frames(input, VideoLimits{});
  EXPECT_DOUBLE_EQ(frames.info().fps, 24.0);
  EXPECT_EQ(frames.info().width, 160);
  EXPECT_EQ(frames.info().height, 120);
  EXPECT_EQ(frames.info().frames, 12u);
  EXPECT_EQ(frames.info().sampled_frames, 12u);
  std::size_t count = 0;
  while (auto frame = frames.next()) {
    EXPECT_EQ(frame->index, count);
    EXPECT_NEAR(frame->time, count / 24.0, 1e-9);
    EXPECT_EQ(frame->bgr.size(), cv::Size(160, 120));
    ++count;
  }
  EXPECT_EQ(count, 12u);
}

TEST_F(VideoFramesTest, SamplesAtTheRateAsked) {
  const std::string path = clip("clip.avi", 30, 30.0, "MJPG");
  ASSERT_FALSE(path.empty());
  VideoInput input;
  input.path = path;
  input.sample_fps = 10.0;
  VideoFrames frames(input, VideoLimits{});
  EXPECT_EQ(frames.info().sampled_frames, 10u);
  std::vector<std::size_t> indices;
  while (auto frame = frames.next()) indices.push_back(frame->index);
  EXPECT_EQ(indices, (std::vector<std::size_t>{0, 3, 6, 9, 12, 15, 18, 21, 24, 27}));
}

// The frames skipped between two sampled ones are decoded too, so the client's leaving is asked
// about at each of them: a sparse sampling of a long video of large frames stops as well.
TEST_F(VideoFramesTest, AVideoWhoseClientLeftStopsBetweenSampledFrames) {
  const std::string path = clip("clip.avi", 30, 30.0, "MJPG");
  ASSERT_FALSE(path.empty());
  VideoInput input;
  input.path = path;
  input.sample_fps = 0.1;  // frame 0 only
  int asked = 0;
  input.abandoned = [&asked] { return ++asked > 5; };
  VideoFrames frames(input, VideoLimits{});
  ASSERT_TRUE(frames.next());  // frame 0, sampled
  try {
    frames.next();
    ADD_FAILURE() << "decoded the whole video for no one";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("its client went away"), std::string::npos);
  }
  EXPECT_EQ(asked, 6) << "asked at each frame skipped, and stopped at the first 'gone'";
}

TEST_F(VideoFramesTest, ReadsWhatElseThisFfmpegWrites) {
  int read = 0;
  for (const auto& [name, fourcc] : std::vector<std::pair<std::string, std::string>>{
           {"clip.webm", "VP80"}, {"clip.mp4", "avc1"}, {"clip.mp4v.mp4", "mp4v"}}) {
    const std::string path = clip(name, 10, 25.0, fourcc);
    if (path.empty()) continue;  // this FFmpeg has no such encoder
    VideoInput input;
    input.path = path;
    VideoFrames frames(input, VideoLimits{});
    std::size_t count = 0;
    while (frames.next()) ++count;
    EXPECT_EQ(count, 10u) << name;
    ++read;
  }
  if (read == 0) GTEST_SKIP() << "this FFmpeg writes none of VP8 WebM, H.264 or MPEG-4 MP4";
}

TEST_F(VideoFramesTest, RefusesWhatIsNotAVideo) {
  cv::Mat image(20, 20, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", image, jpeg);
  VideoInput input;
  input.path = write_bytes(dir_, "photo", std::string(jpeg.begin(), jpeg.end()));
  EXPECT_EQ(code_of([&] { VideoFrames frames(input, {}); }), ErrorCode::kUnsupportedMedia);
  input.path = write_bytes(dir_, "text", "hello, this is not a video at all");
  EXPECT_EQ(code_of([&] { VideoFrames frames(input, {}); }), ErrorCode::kUnsupportedMedia);
  // An AVI header and nothing after it.
  input.path = write_bytes(dir_, "broken", std::string("RIFF\x10\0\0\0AVI LIST", 16));
  EXPECT_EQ(code_of([&] { VideoFrames frames(input, {}); }), ErrorCode::kUnsupportedMedia);
}

TEST_F(VideoFramesTest, RefusesPastTheLimitsFromTheHeader) {
  const std::string path = clip("clip.avi", 30, 10.0, "MJPG");  // 3 s
  ASSERT_FALSE(path.empty());
  VideoInput input;
  input.path = path;
  VideoLimits limits;
  limits.max_seconds = 2.0;
  EXPECT_EQ(code_of([&] { VideoFrames frames(input, limits); }), ErrorCode::kTooLarge);
  limits = {};
  limits.max_frames = 29;
  EXPECT_EQ(code_of([&] { VideoFrames frames(input, limits); }), ErrorCode::kTooLarge);
  input.sample_fps = 5.0;  // 15 frames to analyse: within
  EXPECT_NO_THROW(VideoFrames(input, limits));
  limits = {};
  limits.max_frame_pixels = 160 * 120 - 1;
  EXPECT_EQ(code_of([&] { VideoFrames frames(input, limits); }), ErrorCode::kTooLarge);
}

// Each MJPEG frame states its own size, which FFmpeg decodes at before scaling it to the
// header's: a frame stating more pixels than the limit is refused before any frame decodes.
TEST_F(VideoFramesTest, AnAviFrameStatingMorePixelsThanItsHeaderIsRefusedBeforeDecoding) {
  const std::string path = clip("clip.avi", 6, 10.0, "MJPG");
  ASSERT_FALSE(path.empty());
  auto largest = largest_jpeg_frame_in_file(path);
  ASSERT_TRUE(largest);
  EXPECT_EQ(largest->width, 160);
  EXPECT_EQ(largest->height, 120);
  // Frame 3's SOF says 4000x3000 (the file keeps its length; its scan data stays 160x120's).
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string sof("\xFF\xC0\x00\x11\x08\x00\x78\x00\xA0", 9);
  std::size_t at = bytes.find(sof);
  for (int frame = 0; frame < 3 && at != std::string::npos; ++frame) at = bytes.find(sof, at + 1);
  ASSERT_NE(at, std::string::npos) << "no fourth baseline SOF of 160x120";
  bytes.replace(at + 5, 4, std::string("\x0B\xB8\x0F\xA0", 4));
  const std::string patched = write_bytes(dir_, "patched.avi", bytes);
  largest = largest_jpeg_frame_in_file(patched);
  ASSERT_TRUE(largest);
  EXPECT_EQ(largest->offset, at);
  EXPECT_EQ(largest->width, 4000);
  EXPECT_EQ(largest->height, 3000);
  VideoInput input;
  input.path = patched;
  VideoLimits limits;
  limits.max_frame_pixels = 1'000'000;
  try {
    VideoFrames frames(input, limits);
    ADD_FAILURE() << "opened";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kTooLarge);
    EXPECT_EQ(std::string(e.what()),
              "a frame of the video (its JPEG header at byte " + std::to_string(at) +
                  ") is 4000x3000, over the limit of 1000000 pixels a frame (--max-image-pixels)");
  }
  input.path = path;
  EXPECT_NO_THROW(VideoFrames(input, limits));
}

// The headers are found wherever they are (FFmpeg's demuxer finds frames in nested lists and
// past chunks it does not know), with the checks FFmpeg's decoder makes of a SOF.
TEST(JpegFrameHeaders, AreFoundAnywhereAndOnlyWhenTheyHoldTogether) {
  const std::string sof("\xFF\xC2\x00\x11\x08\x3E\x80\x3E\x80\x03", 10);  // 16000x16000
  const std::string junk = "RIFFxxxxAVI LIST\x04\0\0\0recLISTzzzz" + std::string(300, '\xFF');
  auto found = largest_jpeg_frame(junk + sof + "tail");
  ASSERT_TRUE(found);
  EXPECT_EQ(found->offset, junk.size());
  EXPECT_EQ(found->width, 16000);
  EXPECT_EQ(found->height, 16000);
  std::string bad_length = sof;
  bad_length[3] = '\x12';  // not 8 + 3 x 3
  std::string no_components = sof;
  no_components[9] = '\0';
  std::string dht = sof;
  dht[1] = '\xC4';  // a Huffman table, not a frame
  for (const std::string& other : {bad_length, no_components, dht, sof.substr(0, 9)}) {
    EXPECT_FALSE(largest_jpeg_frame(junk + other)) << other.size();
  }
  // As FFmpeg reads them: a JPEG-LS frame (0xF7), a lossless one of 7 bits (SOF3).
  std::string jpeg_ls = sof;
  jpeg_ls[1] = '\xF7';
  std::string lossless = sof;
  lossless[1] = '\xC3';
  lossless[4] = '\x07';
  for (const std::string& other : {jpeg_ls, lossless}) {
    const auto seen = largest_jpeg_frame(junk + other);
    ASSERT_TRUE(seen);
    EXPECT_EQ(seen->width, 16000);
  }
  std::string no_precision = sof;
  no_precision[4] = '\0';
  EXPECT_FALSE(largest_jpeg_frame(junk + no_precision));
  EXPECT_FALSE(largest_jpeg_frame(std::string(1 << 20, '\xFF')));
  EXPECT_FALSE(largest_jpeg_frame(""));
}

TEST_F(VideoFramesTest, TakesImagesAsFramesAtTheirRate) {
  std::vector<std::string> encoded;
  for (const cv::Mat& frame : bars(6)) {
    std::vector<uchar> png;
    cv::imencode(".png", frame, png);
    encoded.emplace_back(png.begin(), png.end());
  }
  VideoInput input;
  for (const std::string& e : encoded) input.frames.push_back(e);
  input.frames_fps = 2.0;
  VideoFrames frames(input, {});
  EXPECT_DOUBLE_EQ(frames.info().seconds, 3.0);
  std::vector<double> times;
  while (auto frame = frames.next()) times.push_back(frame->time);
  EXPECT_EQ(times, (std::vector<double>{0.0, 0.5, 1.0, 1.5, 2.0, 2.5}));
  VideoLimits limits;
  limits.max_frames = 5;
  EXPECT_EQ(code_of([&] { VideoFrames f(input, limits); }), ErrorCode::kTooLarge);
  encoded[3] = "not an image";
  input.frames[3] = encoded[3];
  VideoFrames broken(input, {});
  EXPECT_EQ(code_of([&] {
              while (broken.next()) {
              }
            }),
            ErrorCode::kUnsupportedMedia);  // as /v1/recognize answers an unknown format
}

}  // namespace
}  // namespace grasp
