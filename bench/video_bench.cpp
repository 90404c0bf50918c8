// A demonstration through POST /v1/recognize/video, in one run: a 640x480, 30 fps clip of one
// hand (apple_grasp.jpg moved 2 px a frame, MJPEG AVI), every frame analysed, by the server in
// this process on 127.0.0.1 with one inference worker. Prints
//   - frames/s through the endpoint and its ratio to the clip's 30 fps (target >= 1.0);
//   - the median cost of a tracked frame over the median landmark forward alone (target <= 1.2);
//   - the palm detector's forwards on tracked frames (target 0).
//
// Environment: GRASP_MODELS_DIR (default: the build's models/) and GRASP_SHARED_DIR (default:
// ../shared beside the source tree).
//
//   build/bench/video_bench [FRAMES]

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

#include "application.h"
#include "bench_util.h"
#include "hand_crop.h"
#include "hand_landmark_classifier.h"
#include "hand_model_config.h"
#include "landmark_model.h"
#include "model_loader.h"
#include "preprocessing.h"
#include "stopwatch.h"
#include "store_connection.h"
#include "test_videos.h"

namespace fs = std::filesystem;
using namespace grasp;

namespace {

using grasp::bench_util::from_env;
using grasp::bench_util::median;

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(10, std::atoi(argv[1])) : 150;
  const fs::path models = from_env("GRASP_MODELS_DIR", GRASP_DEFAULT_MODELS_DIR) / "default";
  const fs::path photo_path =
      from_env("GRASP_SHARED_DIR", GRASP_DEFAULT_SHARED_DIR) / "data/images/apple_grasp.jpg";
  const cv::Mat photo = cv::imread(photo_path.string());
  if (photo.empty() || !fs::exists(models / "model.json")) {
    std::fprintf(stderr, "video_bench: needs %s and %s; skipped\n", photo_path.c_str(),
                 (models / "model.json").c_str());
    return 0;
  }
  const fs::path clip = fs::temp_directory_path() / "grasp-video-bench.avi";
  if (!test::write_video(clip.string(), test::moving_clip(photo, {640, 480}, frames, 2, 0), 30.0,
                         "MJPG")) {
    std::fprintf(stderr, "video_bench: this OpenCV cannot write MJPG AVI\n");
    return 1;
  }
  const std::string video = read_all(clip);
  fs::remove(clip);

  Config config;
  config.threads = 1;
  config.max_video_frames = static_cast<std::size_t>(frames);
  ApplicationParts parts;
  parts.connection = std::make_shared<StoreConnection>(":memory:", StoreConnection::Options{true});
  Application app(config, parts);
  app.start_workers();
  auto classifier = load_hand_landmark_classifier(models.string(), 1, 40'000'000);
  app.serve(serving_model(classifier, ""));
  api::HttpServer& server = app.http();
  server.set_readiness(api::Readiness::kReady);
  const int port = server.bind("127.0.0.1", 0);
  std::thread listener([&] { server.listen(); });
  while (!server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));

  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(600);
  const httplib::MultipartFormDataItems items = {{"video", video, "clip.avi", "video/x-msvideo"},
                                                 {"object", "apple", "", ""}};
  client.Post("/v1/recognize/video", items);  // warm-up: code paged in, buffers allocated
  Stopwatch watch;
  const auto result = client.Post("/v1/recognize/video", items);
  const double wall_s = watch.elapsed_ms() / 1e3;
  server.stop();
  listener.join();
  if (!result || result->status != 200) {
    std::fprintf(stderr, "video_bench: the endpoint failed: %s\n",
                 result ? result->body.c_str() : httplib::to_string(result.error()).c_str());
    return 1;
  }
  const auto body = nlohmann::json::parse(result->body);
  int palm_on_tracked = 0, tracked = 0, searched = 0;
  for (const auto& frame : body["frames"]) {
    const bool is_tracked =
        !frame["hand"].is_null() &&
        frame["hand"]["selection"].get<std::string>().find("tracked") != std::string::npos;
    (is_tracked ? tracked : searched) += 1;
    if (is_tracked) palm_on_tracked += frame["network_runs"]["palm_detector"].get<int>();
  }

  // A tracked frame's cost against one landmark forward, on the classifier alone, in this run.
  const auto* hands = dynamic_cast<const HandLandmarkClassifier*>(classifier.get());
  VideoInput input;
  const fs::path clip2 = fs::temp_directory_path() / "grasp-video-bench-2.avi";
  std::ofstream(clip2, std::ios::binary) << video;
  input.path = clip2.string();
  std::vector<double> frame_ms;
  Stopwatch between;
  hands->classify_video(input, VideoLimits{60.0, 100000, 0}, [&](GraspClassifier::Frame f) {
    const double ms = between.lap_ms();
    if (f.index > 0 && f.output.hand &&
        f.output.hand->selection.find("tracked") != std::string::npos) {
      frame_ms.push_back(ms);
    }
  });
  fs::remove(clip2);
  const HandModelConfig hand_config = read_hand_model_config(models.string());
  LandmarkModel landmarks((models / hand_config.landmark_model).string(), 1);
  const cv::Mat frame = test::placed(photo, {640, 480}, 0, 0);
  HandCrop crop;
  crop.centre = {320, 240};
  crop.side = 300;
  const cv::Mat blob = to_rgb_unit_blob(warp_hand_crop(frame, crop, LandmarkModel::kInputSize));
  std::vector<double> forward_ms;
  for (int i = 0; i < 10; ++i) landmarks.forward(blob);
  for (int i = 0; i < 60; ++i) {
    Stopwatch one;
    landmarks.forward(blob);
    forward_ms.push_back(one.elapsed_ms());
  }

  const double fps = frames / wall_s;
  std::ifstream loadavg("/proc/loadavg");
  std::string load;
  std::getline(loadavg, load);
  std::printf("video_bench: load average %s (other work on the machine slows every figure)\n",
              load.c_str());
  std::printf("video_bench: %d frames of 640x480 at 30 fps (%.1f s of video), every frame\n",
              frames, frames / 30.0);
  std::printf("  endpoint: %.2f s wall, %.1f frames/s, real-time ratio %.2f (target >= 1.0)\n",
              wall_s, fps, fps / 30.0);
  std::printf("  frames tracked %d, searched %d; palm forwards on tracked frames: %d (target 0)\n",
              tracked, searched, palm_on_tracked);
  std::printf("  network runs: palm_detector %d, landmark_model %d\n",
              body["network_runs"].value("palm_detector", 0),
              body["network_runs"].value("landmark_model", 0));
  std::printf(
      "  tracked frame through the classifier (decode, crop, landmark forward, head): median "
      "%.2f ms; landmark forward alone: median %.2f ms; ratio %.2f (target <= 1.2)\n",
      median(frame_ms), median(forward_ms), median(frame_ms) / median(forward_ms));
  return 0;
}
