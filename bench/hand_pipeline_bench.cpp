// Latency of the MediaPipe hand classifier on a 640x480 JPEG made from apple_grasp.jpg, and on
// the hand crop cut from it as the HTTP benchmark cuts one (a square 1.4 times the hand's box):
// each stage, the whole request, and the two networks' forward passes alone (/0 with OpenCV's
// default threads, /1 on one thread: bench/run_http_bench.sh reads both), in the same run. The
// closing lines give each request's network runs and the ratio of its wall time to the forward
// time of those runs (the rest is decoding, resizing, warping and bookkeeping; the target is
// <= 1.15).
//
// Environment: GRASP_MODELS_DIR (default: the build's models/, with default/ and mediapipe/) and
// GRASP_SHARED_DIR (default: ../shared beside the source tree). Without them the benchmarks
// report an error and skip.
//
//   build/bench/hand_pipeline_bench [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench_util.h"
#include "benchmark_frames.h"
#include "error.h"
#include "hand_landmark_classifier.h"
#include "hand_model_config.h"
#include "image_decoder.h"
#include "palm_detector.h"
#include "preprocessing.h"
#include "stopwatch.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

using grasp::bench_util::from_env;
using grasp::bench_util::median;

// Loaded once; nullptr members and `problem` set when something is missing.
// One image a request sends, and what its recognition costs.
struct Request {
  std::string jpeg;
  cv::Mat image;  // the JPEG decoded
  int palm_runs = 0, landmark_runs = 0;
};

struct Fixture {
  std::string problem;
  Request frame;  // 640x480
  Request crop;   // the hand crop of the frame
  std::unique_ptr<HandLandmarkClassifier> classifier;
  std::unique_ptr<PalmDetector> palms;
  // Separate copies for timing the forward passes alone.
  cv::dnn::Net palm_net;
  cv::dnn::Net landmark_net;
  cv::Mat palm_blob;
  cv::Mat landmark_blob;
  // Medians in ms, from the benchmarks that ran, for the summary.
  std::map<std::string, double> medians;
};

std::string encode_jpeg(const cv::Mat& image) {
  std::vector<uchar> bytes;
  cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
  return std::string(bytes.begin(), bytes.end());
}

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    const fs::path models = from_env("GRASP_MODELS_DIR", GRASP_DEFAULT_MODELS_DIR) / "default";
    const fs::path photo =
        from_env("GRASP_SHARED_DIR", GRASP_DEFAULT_SHARED_DIR) / "data/images/apple_grasp.jpg";
    if (!fs::exists(models / "model.json")) {
      x.problem = "no " + (models / "model.json").string() +
                  " (run tools/prepare_default_model.sh BUILD_DIR/models, or set GRASP_MODELS_DIR)";
      return x;
    }
    const cv::Mat original = cv::imread(photo.string());
    if (original.empty()) {
      x.problem = "cannot read " + photo.string() + " (set GRASP_SHARED_DIR)";
      return x;
    }
    const cv::Mat frame = test::camera_frame(original);
    x.frame.jpeg = encode_jpeg(frame);
    x.frame.image = decode_image(x.frame.jpeg, 40'000'000);

    try {
      const HandModelConfig config = read_hand_model_config(models.string());
      x.classifier = std::make_unique<HandLandmarkClassifier>(config, 1, 40'000'000);
      x.palms = std::make_unique<PalmDetector>((models / config.palm_detector).string(), 1);
      x.palm_net = read_onnx_network((models / config.palm_detector).string());
      x.landmark_net = read_onnx_network((models / config.landmark_model).string());
    } catch (const Error& e) {
      x.problem = e.what();
      return x;
    }
    const TrackResult found = x.classifier->track(x.frame.image, std::nullopt);
    if (found.hands.empty()) {
      x.problem = "no hand found in the 640x480 frame of " + photo.string();
      return x;
    }
    x.crop.jpeg =
        encode_jpeg(x.frame.image(test::hand_square(found.hands.front().points, frame.size())));
    x.crop.image = decode_image(x.crop.jpeg, 40'000'000);
    for (Request* r : {&x.frame, &x.crop}) {
      const TrackResult runs = x.classifier->track(r->image, std::nullopt);
      r->palm_runs = runs.palm_forwards;
      r->landmark_runs = runs.landmark_forwards;
    }
    x.palm_blob = to_rgb_unit_blob(letterbox(x.frame.image, {192, 192}).image);
    cv::Mat crop;
    cv::resize(x.frame.image(cv::Rect(160, 120, 320, 320)), crop, {224, 224});
    x.landmark_blob = to_rgb_unit_blob(crop);
    return x;
  }();
  return f;
}

bool ready(benchmark::State& state) {
  if (!fixture().problem.empty()) {
    state.SkipWithError(fixture().problem.c_str());
    return false;
  }
  return true;
}

// Process CPU time, all threads: steadier than wall time when other jobs share the cores.
double cpu_ms() { return 1000.0 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

double forward_ms(cv::dnn::Net& net, const cv::Mat& blob, const std::vector<std::string>& names) {
  Stopwatch watch;
  std::vector<cv::Mat> outs;
  net.setInput(blob);
  net.forward(outs, names);
  benchmark::DoNotOptimize(outs.data());
  return watch.elapsed_ms();
}

const std::vector<std::string> kPalmOutputs = {"regressors", "classificators"};
const std::vector<std::string> kLandmarkOutputs = {"landmarks", "hand_flag", "handedness",
                                                   "world_landmarks"};

// OpenCV's threads for the benchmark's argument: 0 keeps its default (what one request gets on
// an idle server), 1 gives the single-thread time that bounds throughput under full load.
class OpenCvThreads {
 public:
  explicit OpenCvThreads(int64_t threads) : saved_(cv::getNumThreads()) {
    if (threads > 0) cv::setNumThreads(static_cast<int>(threads));
  }
  ~OpenCvThreads() { cv::setNumThreads(saved_); }
  OpenCvThreads(const OpenCvThreads&) = delete;
  OpenCvThreads& operator=(const OpenCvThreads&) = delete;

 private:
  int saved_;
};

void BM_PalmForward(benchmark::State& state) {
  if (!ready(state)) return;
  const OpenCvThreads threads(state.range(0));
  std::vector<double> ms;
  for (auto _ : state)
    ms.push_back(forward_ms(fixture().palm_net, fixture().palm_blob, kPalmOutputs));
  if (state.range(0) == 0) fixture().medians["palm forward"] = median(ms);
  state.counters["median_ms"] = median(ms);
  state.counters["opencv_threads"] = cv::getNumThreads();
}

void BM_LandmarkForward(benchmark::State& state) {
  if (!ready(state)) return;
  const OpenCvThreads threads(state.range(0));
  std::vector<double> ms;
  for (auto _ : state) {
    ms.push_back(forward_ms(fixture().landmark_net, fixture().landmark_blob, kLandmarkOutputs));
  }
  if (state.range(0) == 0) fixture().medians["landmark forward"] = median(ms);
  state.counters["median_ms"] = median(ms);
  state.counters["opencv_threads"] = cv::getNumThreads();
}

void BM_Decode(benchmark::State& state) {
  if (!ready(state)) return;
  std::vector<double> ms;
  for (auto _ : state) {
    Stopwatch watch;
    benchmark::DoNotOptimize(decode_image(fixture().frame.jpeg, 40'000'000).data);
    ms.push_back(watch.elapsed_ms());
  }
  state.counters["median_ms"] = median(ms);
}

// The detector stage: letterbox, forward, decoding and suppression.
void BM_PalmDetect(benchmark::State& state) {
  if (!ready(state)) return;
  std::vector<double> ms;
  for (auto _ : state) {
    Stopwatch watch;
    benchmark::DoNotOptimize(fixture().palms->detect(fixture().frame.image, 0.5).size());
    ms.push_back(watch.elapsed_ms());
  }
  state.counters["median_ms"] = median(ms);
}

// The whole request as the service makes it, with the classifier's own stage timings.
void end_to_end(benchmark::State& state, const Request& request, const std::string& key) {
  std::vector<double> total;
  std::map<std::string, std::vector<double>> stages;
  bool found = false;
  for (auto _ : state) {
    Stopwatch watch;
    const ClassifierOutput out = fixture().classifier->classify(request.jpeg, std::nullopt);
    total.push_back(watch.elapsed_ms());
    for (const auto& [stage, ms] : out.timings) stages[stage].push_back(ms);
    found = out.hand.has_value();
  }
  fixture().medians[key] = median(total);
  state.counters["median_ms"] = median(total);
  for (const auto& [stage, ms] : stages) state.counters[stage + "_ms"] = median(ms);
  state.counters["palm_runs"] = request.palm_runs;
  state.counters["landmark_runs"] = request.landmark_runs;
  state.counters["hand_found"] = found ? 1 : 0;
}

void BM_EndToEnd(benchmark::State& state) {
  if (ready(state)) end_to_end(state, fixture().frame, "end to end");
}

void BM_EndToEndHandCrop(benchmark::State& state) {
  if (ready(state)) end_to_end(state, fixture().crop, "crop end to end");
}

// The ratio, from a request and the forward passes it made timed alone right after it, so that
// both halves see the same load on a shared machine.
void overhead_ratio(benchmark::State& state, const Request& request, const std::string& key) {
  Fixture& f = fixture();
  std::vector<double> ratios, requests, forwards, cpu_ratios;
  for (auto _ : state) {
    Stopwatch watch;
    const double request_cpu = cpu_ms();
    benchmark::DoNotOptimize(
        f.classifier->classify(request.jpeg, std::nullopt).probabilities.data());
    const double request_ms = watch.elapsed_ms();
    const double forward_cpu = cpu_ms();
    double alone = 0.0;
    for (int i = 0; i < request.palm_runs; ++i) {
      alone += forward_ms(f.palm_net, f.palm_blob, kPalmOutputs);
    }
    for (int i = 0; i < request.landmark_runs; ++i) {
      alone += forward_ms(f.landmark_net, f.landmark_blob, kLandmarkOutputs);
    }
    const double end_cpu = cpu_ms();
    ratios.push_back(request_ms / alone);
    cpu_ratios.push_back((forward_cpu - request_cpu) / (end_cpu - forward_cpu));
    requests.push_back(request_ms);
    forwards.push_back(alone);
  }
  f.medians[key + "ratio"] = median(ratios);
  f.medians[key + "cpu ratio"] = median(cpu_ratios);
  f.medians[key + "ratio request"] = median(requests);
  f.medians[key + "ratio forwards"] = median(forwards);
  state.counters["ratio"] = median(ratios);
  state.counters["cpu_ratio"] = median(cpu_ratios);
  state.counters["request_ms"] = median(requests);
  state.counters["forwards_ms"] = median(forwards);
}

void BM_OverheadRatio(benchmark::State& state) {
  if (ready(state)) overhead_ratio(state, fixture().frame, "");
}

void BM_OverheadRatioHandCrop(benchmark::State& state) {
  if (ready(state)) overhead_ratio(state, fixture().crop, "crop ");
}

BENCHMARK(BM_Decode)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_PalmForward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_LandmarkForward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PalmDetect)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_EndToEnd)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_EndToEndHandCrop)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_OverheadRatio)->Unit(benchmark::kMillisecond)->MinTime(5.0);
BENCHMARK(BM_OverheadRatioHandCrop)->Unit(benchmark::kMillisecond)->MinTime(5.0);

void print_request_summary(const char* what, const Request& r, const std::string& key,
                           const std::string& end_to_end) {
  Fixture& f = fixture();
  if (!f.medians.count(key + "ratio")) return;
  std::printf(
      "\n%s: %d palm + %d landmark runs; interleaved medians: request %.1f ms, its forward passes "
      "alone %.1f ms\nratio end-to-end / forward = %.3f wall, %.3f process CPU (target <= 1.15)\n",
      what, r.palm_runs, r.landmark_runs, f.medians[key + "ratio request"],
      f.medians[key + "ratio forwards"], f.medians[key + "ratio"], f.medians[key + "cpu ratio"]);
  if (f.medians.count("palm forward") && f.medians.count("landmark forward") &&
      f.medians.count(end_to_end)) {
    const double forwards =
        r.palm_runs * f.medians["palm forward"] + r.landmark_runs * f.medians["landmark forward"];
    std::printf(
        "from the separate benchmarks (comparable only on an idle machine): %.1f ms / "
        "%.1f ms = %.3f\n",
        f.medians[end_to_end], forwards, f.medians[end_to_end] / forwards);
  }
}

void print_summary() {
  Fixture& f = fixture();
  if (!f.problem.empty()) return;
  print_request_summary("640x480 frame", f.frame, "", "end to end");
  print_request_summary("hand crop", f.crop, "crop ", "crop end to end");
}

}  // namespace
}  // namespace grasp

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  grasp::print_summary();
  return 0;
}
