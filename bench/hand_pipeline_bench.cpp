// Latency of the MediaPipe hand classifier on a 640x480 JPEG made from apple_grasp.jpg: each
// stage, the whole request, and the two networks' forward passes alone (/0 with OpenCV's default
// threads, /1 on one thread: bench/run_http_bench.sh reads both), in the same run. The closing
// line is the ratio of a request's wall time to the forward time of the network runs it made
// (the rest is decoding, resizing, warping and bookkeeping; the target is <= 1.15).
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

fs::path from_env(const char* variable, const char* fallback) {
  const char* value = std::getenv(variable);
  return value != nullptr && *value != '\0' ? fs::path(value) : fs::path(fallback);
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

// Loaded once; nullptr members and `problem` set when something is missing.
struct Fixture {
  std::string problem;
  std::string jpeg;  // 640x480
  cv::Mat image;     // the JPEG decoded
  std::unique_ptr<HandLandmarkClassifier> classifier;
  std::unique_ptr<PalmDetector> palms;
  // Separate copies for timing the forward passes alone.
  cv::dnn::Net palm_net;
  cv::dnn::Net landmark_net;
  cv::Mat palm_blob;
  cv::Mat landmark_blob;
  // Medians in ms, from the benchmarks that ran, for the summary.
  std::map<std::string, double> medians;
  double palm_runs = 0, landmark_runs = 0;
};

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
    // Fit the photo into 640x480 keeping its aspect, on grey, as a camera frame would hold it.
    const double scale = std::min(640.0 / original.cols, 480.0 / original.rows);
    cv::Mat resized;
    cv::resize(original, resized, {}, scale, scale, cv::INTER_AREA);
    cv::Mat frame(480, 640, CV_8UC3, cv::Scalar::all(128));
    resized.copyTo(frame(
        cv::Rect((640 - resized.cols) / 2, (480 - resized.rows) / 2, resized.cols, resized.rows)));
    std::vector<uchar> bytes;
    cv::imencode(".jpg", frame, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
    x.jpeg.assign(bytes.begin(), bytes.end());
    x.image = decode_image(x.jpeg, 40'000'000);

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
    x.palm_blob = to_rgb_unit_blob(letterbox(x.image, {192, 192}).image);
    cv::Mat crop;
    cv::resize(x.image(cv::Rect(160, 120, 320, 320)), crop, {224, 224});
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
    benchmark::DoNotOptimize(decode_image(fixture().jpeg, 40'000'000).data);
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
    benchmark::DoNotOptimize(fixture().palms->detect(fixture().image, 0.5).size());
    ms.push_back(watch.elapsed_ms());
  }
  state.counters["median_ms"] = median(ms);
}

// The whole request as the service makes it, with the classifier's own stage timings.
void BM_EndToEnd(benchmark::State& state) {
  if (!ready(state)) return;
  std::vector<double> total;
  std::map<std::string, std::vector<double>> stages;
  bool found = false;
  for (auto _ : state) {
    Stopwatch watch;
    const ClassifierOutput out = fixture().classifier->classify(fixture().jpeg, std::nullopt);
    total.push_back(watch.elapsed_ms());
    for (const auto& [stage, ms] : out.timings) stages[stage].push_back(ms);
    found = out.hand.has_value();
  }
  const TrackResult track = fixture().classifier->track(fixture().image, std::nullopt);
  fixture().palm_runs = track.palm_forwards;
  fixture().landmark_runs = track.landmark_forwards;
  fixture().medians["end to end"] = median(total);
  state.counters["median_ms"] = median(total);
  for (const auto& [stage, ms] : stages) state.counters[stage + "_ms"] = median(ms);
  state.counters["palm_runs"] = track.palm_forwards;
  state.counters["landmark_runs"] = track.landmark_forwards;
  state.counters["hand_found"] = found ? 1 : 0;
}

// The ratio, from a request and the forward passes it made timed alone right after it, so that
// both halves see the same load on a shared machine.
void BM_OverheadRatio(benchmark::State& state) {
  if (!ready(state)) return;
  Fixture& f = fixture();
  const TrackResult track = f.classifier->track(f.image, std::nullopt);
  std::vector<double> ratios, requests, forwards, cpu_ratios;
  for (auto _ : state) {
    Stopwatch watch;
    const double request_cpu = cpu_ms();
    benchmark::DoNotOptimize(f.classifier->classify(f.jpeg, std::nullopt).probabilities.data());
    const double request = watch.elapsed_ms();
    const double forward_cpu = cpu_ms();
    double alone = 0.0;
    for (int i = 0; i < track.palm_forwards; ++i) {
      alone += forward_ms(f.palm_net, f.palm_blob, kPalmOutputs);
    }
    for (int i = 0; i < track.landmark_forwards; ++i) {
      alone += forward_ms(f.landmark_net, f.landmark_blob, kLandmarkOutputs);
    }
    const double end_cpu = cpu_ms();
    ratios.push_back(request / alone);
    cpu_ratios.push_back((forward_cpu - request_cpu) / (end_cpu - forward_cpu));
    requests.push_back(request);
    forwards.push_back(alone);
  }
  f.medians["ratio"] = median(ratios);
  f.medians["cpu ratio"] = median(cpu_ratios);
  f.medians["ratio request"] = median(requests);
  f.medians["ratio forwards"] = median(forwards);
  state.counters["ratio"] = median(ratios);
  state.counters["cpu_ratio"] = median(cpu_ratios);
  state.counters["request_ms"] = median(requests);
  state.counters["forwards_ms"] = median(forwards);
}

BENCHMARK(BM_Decode)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_PalmForward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_LandmarkForward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PalmDetect)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_EndToEnd)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_OverheadRatio)->Unit(benchmark::kMillisecond)->MinTime(5.0);

void print_summary() {
  Fixture& f = fixture();
  if (!f.problem.empty() || !f.medians.count("ratio")) return;
  std::printf(
      "\nrequest: %.0f palm + %.0f landmark runs; interleaved medians: request %.1f ms, "
      "its forward passes alone %.1f ms\nratio end-to-end / forward = %.3f wall, %.3f process CPU "
      "(target <= 1.15)\n",
      f.palm_runs, f.landmark_runs, f.medians["ratio request"], f.medians["ratio forwards"],
      f.medians["ratio"], f.medians["cpu ratio"]);
  if (f.medians.count("palm forward") && f.medians.count("landmark forward") &&
      f.medians.count("end to end")) {
    const double forwards =
        f.palm_runs * f.medians["palm forward"] + f.landmark_runs * f.medians["landmark forward"];
    std::printf(
        "from the separate benchmarks (comparable only on an idle machine): %.1f ms / "
        "%.1f ms = %.3f\n",
        f.medians["end to end"], forwards, f.medians["end to end"] / forwards);
  }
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
