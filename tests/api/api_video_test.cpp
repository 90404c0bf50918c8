// POST /v1/recognize/video in-process: videos made here (test_videos.h), the colour test model
// for the refusals and the default MediaPipe model (GRASP_MODELS_DIR, with the shared photos in
// GRASP_SHARED_DIR) for tracking and segments; those tests skip, saying why, without them.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <future>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "api_server.h"
#include "error.h"
#include "hand_landmark_classifier.h"
#include "shared_photos_test.h"
#include "temp_dir.h"
#include "test_videos.h"

namespace grasp {
namespace {

using test::ApiServer;
using test::is_error;
using test::json_of;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Frames that differ, no hand in them.
std::vector<cv::Mat> plain_frames(int count) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < count; ++i) {
    cv::Mat frame(120, 160, CV_8UC3, cv::Scalar(30, 90, 150));
    cv::circle(frame, {10 + 5 * i, 60}, 8, cv::Scalar(255, 255, 255), -1);
    out.push_back(frame);
  }
  return out;
}

std::string avi_of(const std::vector<cv::Mat>& frames, double fps) {
  test::TempDir dir;
  const std::string path = dir.file("clip.avi");
  if (!test::write_video(path, frames, fps, "MJPG")) return "";
  return read_all(path);
}

httplib::Result post_video(httplib::Client& client, const std::string& video,
                           httplib::MultipartFormDataItems fields = {},
                           const httplib::Headers& headers = {}) {
  fields.push_back({"video", video, "clip.avi", "video/x-msvideo"});
  return client.Post("/v1/recognize/video", headers, fields);
}

TEST(ApiVideo, AModelThatTakesNoVideoSaysSo) {
  ApiServer server;
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  const std::string video = avi_of(plain_frames(3), 10.0);
  ASSERT_FALSE(video.empty());
  auto client = server.client();
  EXPECT_TRUE(
      is_error(post_video(client, video), 415, "unsupported_media_type", "does not take videos"));
}

TEST(ApiVideo, ABodyThatIsNotAVideoIsRefusedBeforeAnyNetworkRuns) {
  ApiServer server;
  auto client = server.client();
  EXPECT_TRUE(is_error(client.Post("/v1/recognize/video", "hello", "text/plain"), 415,
                       "unsupported_media_type", "video/*"));
  EXPECT_TRUE(
      is_error(client.Post("/v1/recognize/video", "", "video/mp4"), 400, "invalid_input", "empty"));
  httplib::MultipartFormDataItems none = {{"object", "apple", "", ""}};
  EXPECT_TRUE(is_error(client.Post("/v1/recognize/video", none), 400, "invalid_input",
                       "no \"video\" part"));
  httplib::MultipartFormDataItems bad_fps = {{"fps", "fast", "", ""}};
  EXPECT_TRUE(is_error(post_video(client, "x", bad_fps), 400, "invalid_input", "fps"));
  for (const char* fps : {"0", "-1"}) {  // "all" is how every frame is asked for
    httplib::MultipartFormDataItems no_rate = {{"fps", fps, "", ""}};
    EXPECT_TRUE(is_error(post_video(client, "x", no_rate), 400, "invalid_input",
                         "fps must be a positive number, or \"all\""))
        << fps;
  }
  httplib::MultipartFormDataItems bad_objects = {{"objects", "[{\"from\": 1}]", "", ""}};
  EXPECT_TRUE(is_error(post_video(client, "x", bad_objects), 400, "invalid_input", "objects"));
  // A field no video request reads, and a segment's field on a recognition, are refused.
  httplib::MultipartFormDataItems misspelt = {{"fsp", "5", "", ""}};
  EXPECT_TRUE(is_error(post_video(client, "x", misspelt), 400, "invalid_input",
                       "unknown field \"fsp\" (known: video, frame, object, objects, roi, "
                       "affordance, smoothing, fps, frames_fps, switch_cost)"));
  httplib::MultipartFormDataItems segment_field = {{"grasp", "medium_wrap", "", ""}};
  EXPECT_TRUE(is_error(post_video(client, "x", segment_field), 400, "invalid_input",
                       "unknown field \"grasp\""));
}

TEST(ApiVideo, ABodyOverTheLimitIs413InTheErrorShape) {
  ApiServer::Setup setup;
  setup.options.max_body_bytes = 64 << 10;
  ApiServer server(setup);
  auto client = server.client();
  EXPECT_TRUE(is_error(client.Post("/v1/recognize/video", std::string(100 << 10, 'x'), "video/mp4"),
                       413, "too_large"));
}

// A video model whose first frame is done at once and whose others wait until the test lets
// them go (or 20 s pass): the NDJSON line of a done frame must reach the client while later
// frames are still being recognized.
class HeldVideoClassifier : public GraspClassifier {
 public:
  HeldVideoClassifier() {
    info_.name = "held";
    info_.kind = "fake";
    info_.version = "1";
    info_.labels = {"medium_wrap", "power_sphere"};
    info_.prior = {0.5, 0.5};
  }
  const ModelInfo& info() const override { return info_; }
  ClassifierOutput classify(std::string_view, const std::optional<Roi>&) const override {
    ClassifierOutput out;
    out.probabilities = {0.7, 0.3};
    return out;
  }
  VideoInfo probe_video(const VideoInput&, const VideoLimits&) const override {
    return {10.0, 3, 3, 0.3, 160, 120};
  }
  void classify_video(const VideoInput&, const VideoLimits&,
                      const std::function<void(Frame)>& each) const override {
    each({0, 0.0, classify("", std::nullopt)});
    held_back_ =
        released_.get_future().wait_for(std::chrono::seconds(20)) != std::future_status::ready;
    for (std::size_t i = 1; i < 3; ++i) each({i, 0.1 * static_cast<double>(i), classify("", {})});
  }
  void release() const { released_.set_value(); }
  // True when the frames after the first waited the whole 20 s, unreleased.
  bool timed_out() const { return held_back_; }

 private:
  ModelInfo info_;
  mutable std::promise<void> released_;
  mutable bool held_back_ = false;
};

// Every frame of `video` (an AVI) asked for as an NDJSON stream.
httplib::Request ndjson_request(const std::string& video) {
  httplib::Request request;
  request.method = "POST";
  request.path = "/v1/recognize/video?fps=all";
  request.headers = {{"Accept", "application/x-ndjson"}, {"Content-Type", "video/x-msvideo"}};
  request.body = video;
  return request;
}

TEST(ApiVideo, EachFramesNdjsonLineReachesTheClientBeforeTheNextFrameIsDone) {
  auto model = std::make_shared<HeldVideoClassifier>();
  ApiServer::Setup setup;
  setup.model = model;
  ApiServer server(setup);
  const std::string video = avi_of(plain_frames(3), 10.0);
  ASSERT_FALSE(video.empty());

  httplib::Request request = ndjson_request(video);
  std::string received;
  bool released = false;
  std::vector<std::string> lines_before_release;
  request.content_receiver = [&](const char* data, std::size_t size, std::uint64_t, std::uint64_t) {
    received.append(data, size);
    if (!released && received.find("\"type\":\"frame\"") != std::string::npos) {
      std::istringstream lines(received);
      for (std::string line; std::getline(lines, line);) lines_before_release.push_back(line);
      released = true;
      model->release();
    }
    return true;
  };
  auto client = server.client();
  client.set_read_timeout(60, 0);
  const auto result = client.send(request);
  ASSERT_TRUE(result) << httplib::to_string(result.error());
  ASSERT_EQ(result->status, 200) << received;
  EXPECT_TRUE(released) << "no frame line arrived while the other frames were held: " << received;
  EXPECT_FALSE(model->timed_out()) << "the first frame's line was held back until the end";
  ASSERT_GE(lines_before_release.size(), 2U) << received;
  EXPECT_EQ(nlohmann::json::parse(lines_before_release[0])["type"], "video");
  EXPECT_EQ(nlohmann::json::parse(lines_before_release[1])["index"], 0);
  std::istringstream all(received);
  std::size_t count = 0;
  for (std::string line; std::getline(all, line);) ++count;
  EXPECT_EQ(count, 1U + 3U + 1U) << received;
}

// Each video holds a worker while it lasts; with two workers one video runs at a time, a second
// is 503 with Retry-After (before its NDJSON 200 would leave), and images are still answered.
TEST(ApiVideo, VideosLeaveAWorkerToImages) {
  auto model = std::make_shared<HeldVideoClassifier>();
  ApiServer::Setup setup;
  setup.model = model;
  setup.workers = true;
  setup.options.threads = 2;
  setup.config.threads = 2;
  ApiServer server(setup);
  const std::string video = avi_of(plain_frames(3), 10.0);
  ASSERT_FALSE(video.empty());
  std::promise<void> first_frame;
  auto running = std::async(std::launch::async, [&] {
    httplib::Request request = ndjson_request(video);
    std::string received;
    bool told = false;
    request.content_receiver = [&](const char* data, std::size_t size, std::uint64_t,
                                   std::uint64_t) {
      received.append(data, size);
      if (!told && received.find("\"type\":\"frame\"") != std::string::npos) {
        told = true;
        first_frame.set_value();
      }
      return true;
    };
    auto client = server.client();
    client.set_read_timeout(60, 0);
    const auto result = client.send(request);
    if (!told) first_frame.set_value();
    return result ? result->status : -1;
  });
  ASSERT_EQ(first_frame.get_future().wait_for(std::chrono::seconds(20)), std::future_status::ready);
  auto client = server.client();
  const auto second = client.Post("/v1/recognize/video", video, "video/x-msvideo");
  EXPECT_TRUE(is_error(second, 503, "unavailable", "1 video is being recognized"));
  EXPECT_FALSE(second->get_header_value("Retry-After").empty());
  const auto streamed = client.Post("/v1/recognize/video", {{"Accept", "application/x-ndjson"}},
                                    video, "video/x-msvideo");
  EXPECT_TRUE(is_error(streamed, 503, "unavailable", "as many as this server runs at once"));
  const auto image = client.Post("/v1/recognize", "not read: the model is a fake", "image/png");
  ASSERT_TRUE(image);
  EXPECT_EQ(image->status, 200) << image->body;
  model->release();
  EXPECT_EQ(running.get(), 200);
  EXPECT_FALSE(model->timed_out());
}

class ApiVideoHandsTest : public test::SharedPhotosTest {
 protected:
  static void SetUpTestSuite() {
    // The build's models and ../shared unless the environment names others.
    setenv("GRASP_MODELS_DIR", GRASP_BUILD_MODELS_DIR, 0);
    setenv("GRASP_SHARED_DIR", GRASP_SHARED_DIR, 0);
    const auto model = test::default_model_dir();
    if (!model) return;
    try {
      classifier_ = load_hand_landmark_classifier(model->string(), 1, 40'000'000);
    } catch (const Error& e) {
      load_error_ = e.what();
    }
  }
  static void TearDownTestSuite() { classifier_.reset(); }
  void SetUp() override { require_model_and_photos(classifier_ != nullptr, load_error_); }

  std::unique_ptr<ApiServer> server(Config config = {}) {
    ApiServer::Setup setup;
    setup.model = classifier_;
    setup.config = config;
    return std::make_unique<ApiServer>(setup);
  }

  cv::Mat photo(const std::string& name) {
    const cv::Mat image = cv::imread((images_ / name).string());
    if (image.empty()) ADD_FAILURE() << images_ / name << " is missing";
    return image;
  }
  std::string apple_clip(int frames, double fps = 30.0) {
    return avi_of(test::moving_clip(photo("apple_grasp.jpg"), {640, 480}, frames, 3, 1), fps);
  }

  static std::shared_ptr<const GraspClassifier> classifier_;
  static std::string load_error_;
};

std::shared_ptr<const GraspClassifier> ApiVideoHandsTest::classifier_;
std::string ApiVideoHandsTest::load_error_;

TEST_F(ApiVideoHandsTest, AClipOfOneGraspGivesEveryFrameAndOneSegment) {
  auto s = server();
  auto client = s->client();
  const auto result = post_video(client, apple_clip(12), {{"object", "apple", "", ""}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const auto body = json_of(result);
  ASSERT_EQ(body["frames"].size(), 12u);
  EXPECT_EQ(body["video"]["frames"], 12);
  EXPECT_EQ(body["labels"].size(), body["frames"][0]["fused"].size());
  for (const auto& frame : body["frames"]) {
    EXPECT_FALSE(frame["hand"].is_null()) << frame["index"];
    EXPECT_EQ(frame["hand"]["landmarks"].size(), 21u);
    if (frame["index"] != 0) {
      EXPECT_EQ(frame["network_runs"]["palm_detector"], 0) << frame["index"];
    }
  }
  // The palm search ran on the first frame at most: tracking held after it.
  EXPECT_EQ(body["network_runs"]["palm_detector"],
            body["frames"][0]["network_runs"]["palm_detector"]);
  ASSERT_EQ(body["segments"].size(), 1u);
  const auto& segment = body["segments"][0];
  EXPECT_EQ(segment["first_frame"], 0);
  EXPECT_EQ(segment["last_frame"], 11);
  EXPECT_EQ(segment["object"], "apple");
  EXPECT_NEAR(segment["end"].get<double>(), 12 / 30.0, 1e-3);
}

TEST_F(ApiVideoHandsTest, ACutFromOneGraspToAnotherGivesTwoSegmentsSplitAtTheCut) {
  // Two photos the model reads as different grasps; the clip cuts at frame 20.
  std::vector<cv::Mat> frames = test::moving_clip(photo("apple_grasp.jpg"), {640, 480}, 20, 2, 0);
  for (const cv::Mat& f :
       test::moving_clip(photo("pexels-daria-shevtsova-1578238.jpg"), {640, 480}, 20, 2, 0)) {
    frames.push_back(f);
  }
  auto s = server();
  auto client = s->client();
  const auto result = post_video(client, avi_of(frames, 20.0));
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const auto body = json_of(result);
  ASSERT_EQ(body["segments"].size(), 2u) << body["segments"].dump();
  EXPECT_NE(body["segments"][0]["grasp"], body["segments"][1]["grasp"]);
  const int cut = body["segments"][1]["first_frame"];
  EXPECT_NEAR(cut, 20, 3);
  EXPECT_NEAR(body["segments"][1]["start"].get<double>(), cut / 20.0, 1e-3);
}

TEST_F(ApiVideoHandsTest, NdjsonStreamsAHeaderALinePerFrameAndTheSegments) {
  auto s = server();
  auto client = s->client();
  const auto result = post_video(client, apple_clip(6), {{"fps", "all", "", ""}},
                                 {{"Accept", "application/x-ndjson"}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/x-ndjson");
  std::istringstream lines(result->body);
  std::vector<nlohmann::json> parsed;
  for (std::string line; std::getline(lines, line);) parsed.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(parsed.size(), 1u + 6u + 1u);
  EXPECT_EQ(parsed.front()["type"], "video");
  for (std::size_t i = 1; i <= 6; ++i) {
    EXPECT_EQ(parsed[i]["type"], "frame");
    EXPECT_EQ(parsed[i]["index"], i - 1);
  }
  EXPECT_EQ(parsed.back()["type"], "segments");
  EXPECT_EQ(parsed.back()["segments"].size(), 1u);
  // The same parts, under the same names, as the one JSON answer's.
  EXPECT_EQ(parsed.back()["frames_analysed"], parsed.size() - 2) << parsed.back().dump();
  EXPECT_FALSE(parsed.back().contains("frames"));
}

TEST_F(ApiVideoHandsTest, SamplingAtAnFpsAnalysesThoseFramesOnly) {
  auto s = server();
  auto client = s->client();
  const auto result = post_video(client, apple_clip(30), {{"fps", "10", "", ""}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const auto body = json_of(result);
  ASSERT_EQ(body["frames"].size(), 10u);
  EXPECT_EQ(body["frames"][1]["index"], 3);
  EXPECT_NEAR(body["frames"][1]["time"].get<double>(), 0.1, 1e-6);
}

TEST_F(ApiVideoHandsTest, FramesSentAsImagesAreAVideoAtTheirRate) {
  auto s = server();
  auto client = s->client();
  httplib::MultipartFormDataItems items = {{"frames_fps", "5", "", ""}};
  for (const cv::Mat& frame : test::moving_clip(photo("apple_grasp.jpg"), {640, 480}, 4, 3, 0)) {
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", frame, jpeg);
    items.push_back({"frame", std::string(jpeg.begin(), jpeg.end()), "f.jpg", "image/jpeg"});
  }
  const auto result = client.Post("/v1/recognize/video", items);
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const auto body = json_of(result);
  ASSERT_EQ(body["frames"].size(), 4u);
  EXPECT_NEAR(body["frames"][3]["time"].get<double>(), 0.6, 1e-6);
  EXPECT_EQ(body["frames"][3]["network_runs"]["palm_detector"], 0);
}

// A truncated file said nothing of the frames it lost, and one whose frames were all garbage
// answered 200 with no frame analysed.
TEST_F(ApiVideoHandsTest, ATruncatedVideoSaysSoAndOneWithNoFrameThatDecodesIs415) {
  auto s = server(Config{});
  auto client = s->client();
  const std::string clip = apple_clip(30);
  const auto whole = post_video(client, clip, {{"fps", "10", "", ""}});
  ASSERT_TRUE(whole);
  ASSERT_EQ(whole->status, 200) << whole->body;
  EXPECT_EQ(json_of(whole)["notes"], nlohmann::json::array());
  const auto cut = post_video(client, clip.substr(0, clip.size() / 2), {{"fps", "10", "", ""}});
  ASSERT_TRUE(cut);
  ASSERT_EQ(cut->status, 200) << cut->body;
  const auto body = json_of(cut);
  ASSERT_EQ(body["notes"].size(), 1u) << cut->body;
  EXPECT_NE(body["notes"][0].get<std::string>().find("frames sampled decoded"), std::string::npos);
  EXPECT_LT(body["frames_analysed"].get<int>(), body["video"]["sampled_frames"].get<int>());
  std::string garbage = clip.substr(0, 4096);
  for (std::size_t i = 0; i < clip.size() - 4096; ++i) garbage += static_cast<char>(i * 7919 % 251);
  EXPECT_TRUE(is_error(post_video(client, garbage), 415, "unsupported_media_type",
                       "no frame of the video decodes"));
}

TEST_F(ApiVideoHandsTest, TooLongOrTooManyFramesIs413BeforeAnyFrameIsAnalysed) {
  Config config;
  config.max_video_seconds = 1;
  config.max_video_frames = 20;
  auto s = server(config);
  auto client = s->client();
  EXPECT_TRUE(
      is_error(post_video(client, apple_clip(45)), 413, "too_large", "--max-video-seconds"));
  EXPECT_TRUE(is_error(post_video(client, apple_clip(25)), 413, "too_large", "--max-video-frames"));
  const auto sampled = post_video(client, apple_clip(25), {{"fps", "10", "", ""}});
  ASSERT_TRUE(sampled);
  EXPECT_EQ(sampled->status, 200) << sampled->body;
  EXPECT_TRUE(is_error(post_video(client,
                                  "RIFF\x10\x00\x00\x00"
                                  "AVI junk junk junk"),
                       415, "unsupported_media_type"));
  EXPECT_TRUE(is_error(post_video(client, read_all((images_ / "apple_grasp.jpg").string())), 415,
                       "unsupported_media_type", "not a video"));
}

// A segment labelled through the page's Label segment button: each frame sampled in it is an
// annotation of the video's object, and labelling it again relabels those frames.
TEST_F(ApiVideoHandsTest, ALabelledSegmentStoresItsFramesAndRelabelsThemWhenSentAgain) {
  auto s = server();
  auto client = s->client();
  const std::string clip = apple_clip(12);  // frames at i / 30 s
  const auto label = [&](const std::string& grasp, const std::string& from, const std::string& to) {
    httplib::MultipartFormDataItems fields = {
        {"object", "apple", "", ""}, {"fps", "all", "", ""},
        {"grasp", grasp, "", ""},    {"from", from, "", ""},
        {"to", to, "", ""},          {"subject", "alice", "", ""},
        {"source", "demo", "", ""},  {"video", clip, "clip.avi", "video/x-msvideo"}};
    return client.Post("/v1/annotations/video", fields);
  };
  ASSERT_EQ(client.Get("/v1/objects/apple")->status, 404) << "the labels create the object";
  const auto first = label("power_sphere", "0.1", "0.3");
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 201) << first->body;
  const auto body = json_of(first);
  ASSERT_EQ(body["frames"], 7) << "frames 3 to 9";
  EXPECT_EQ(body["annotations"][0]["source"], "demo#3");
  EXPECT_EQ(body["annotations"][6]["source"], "demo#9");
  for (const auto& annotation : body["annotations"]) {
    EXPECT_EQ(annotation["object"], "apple");
    EXPECT_EQ(annotation["grasp"], "power_sphere");
    EXPECT_GT(annotation["features"].get<int>(), 0) << "the frame's features are kept";
  }
  const auto after = json_of(client.Get("/v1/objects/apple"))["counts"];
  EXPECT_EQ(after, (nlohmann::json{{"power_sphere", 7.0}}));
  // Relabelled: the same seven frames, now another grasp; the old counts go back out.
  const auto again = label("medium_wrap", "0.1", "0.3");
  ASSERT_EQ(again->status, 201) << again->body;
  const auto relabelled = json_of(client.Get("/v1/objects/apple"))["counts"];
  EXPECT_EQ(relabelled, (nlohmann::json{{"medium_wrap", 7.0}}));
  EXPECT_EQ(json_of(client.Get("/v1/annotations?subject=alice"))["count"], 7);
  // Refused before anything is stored: a range with no frame, an unknown grasp, from > to.
  EXPECT_TRUE(is_error(label("medium_wrap", "5", "6"), 400, "invalid_input",
                       "the segment starts at 5 s, after the video's last frame at 0.366667 s"));
  EXPECT_TRUE(is_error(label("medium_wrap", "0.101", "0.13"), 400, "invalid_input",
                       "no sampled frame lies between 0.101 and 0.13 s"));
  EXPECT_TRUE(is_error(label("pinch of salt", "0", "0.3"), 400, "invalid_input", "pinch"));
  EXPECT_TRUE(is_error(label("medium_wrap", "0.3", "0.1"), 400, "invalid_input", "from"));
  EXPECT_EQ(json_of(client.Get("/v1/annotations?subject=alice"))["count"], 7);
}

// Without a source, a video's frames are the video's own ("video:<its hash>#i"): two videos
// labelled so keep each other's labels. And a segment spanning two objects is stored in one
// transaction: when a later frame's label fails (its source and index over 100 bytes), none is.
TEST_F(ApiVideoHandsTest, SegmentsOfTwoVideosOrTwoObjectsAreStoredWholeAndApart) {
  auto s = server();
  auto client = s->client();
  const auto label = [&](const std::string& clip, httplib::MultipartFormDataItems fields) {
    fields.push_back({"grasp", "power_sphere", "", ""});
    fields.push_back({"fps", "all", "", ""});
    fields.push_back({"from", "0", "", ""});
    fields.push_back({"to", "0.4", "", ""});
    fields.push_back({"video", clip, "clip.avi", "video/x-msvideo"});
    return client.Post("/v1/annotations/video", fields);
  };
  const auto one = label(apple_clip(4), {{"object", "apple", "", ""}});
  ASSERT_EQ(one->status, 201) << one->body;
  const auto two = label(apple_clip(5), {{"object", "apple", "", ""}});
  ASSERT_EQ(two->status, 201) << two->body;
  const std::string first_source = json_of(one)["annotations"][0]["source"];
  EXPECT_EQ(first_source.rfind("video:", 0), 0u) << first_source;
  EXPECT_EQ(first_source.size(), std::string("video:0123456789abcdef#0").size());
  EXPECT_NE(json_of(two)["annotations"][0]["source"], first_source);
  // Given empty, the source is the video's own too: "#0" would be every such video's frame 0.
  const auto blank = label(apple_clip(4), {{"object", "apple", "", ""}, {"source", "", "", ""}});
  ASSERT_EQ(blank->status, 201) << blank->body;
  EXPECT_EQ(json_of(blank)["annotations"][0]["source"], first_source) << "the same video again";
  EXPECT_EQ(json_of(client.Get("/v1/annotations"))["count"], 9) << "4 frames and 5 kept";
  EXPECT_EQ(json_of(client.Get("/v1/objects/apple"))["counts"],
            (nlohmann::json{{"power_sphere", 9.0}}));

  // Frames 0-6 are the apple's, 7-11 the ball's; "#10" makes a 98-byte source 101 bytes.
  const auto split = label(
      apple_clip(12),
      {{"objects",
        R"([{"from": 0, "to": 0.2, "object": "apple"}, {"from": 0.2, "to": 1, "object": "ball"}])",
        "", ""},
       {"source", std::string(98, 's'), "", ""}});
  EXPECT_TRUE(is_error(split, 400, "invalid_input", "longer than 100 bytes"));
  EXPECT_EQ(json_of(client.Get("/v1/annotations"))["count"], 9);
  EXPECT_EQ(json_of(client.Get("/v1/objects/apple"))["counts"],
            (nlohmann::json{{"power_sphere", 9.0}}));
  EXPECT_EQ(client.Get("/v1/objects/ball")->status, 404);
}

}  // namespace
}  // namespace grasp
