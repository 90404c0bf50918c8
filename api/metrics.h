#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

#include "inference_queue.h"

namespace grasp::api {

// Counters and histograms for GET /metrics, rendered in the Prometheus text format (0.0.4).
// Every method is safe from any thread.
class Metrics {
 public:
  // Upper bounds of the latency buckets, in seconds (plus +Inf).
  static constexpr std::array<double, 12> kBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                                      0.1,   0.25,   0.5,   1.0,  2.5,   10.0};

  // One finished request: `route` is the route pattern (or "static", "unmatched").
  void record_request(const std::string& method, const std::string& route, int status,
                      double seconds);
  // One stage of a recognition (decode, detect, landmarks, head, fuse, database, ...).
  void record_stage(const std::string& stage, double seconds);

  void request_started() { ++in_flight_; }
  void request_finished() { --in_flight_; }
  std::int64_t in_flight() const { return in_flight_; }

  // The values read at scrape time, not kept here.
  struct Gauges {
    std::int64_t affordance_revision = 0;
    double model_load_seconds = 0.0;  // 0 until a model is loaded
    bool ready = false;
    bool draining = false;
    InferenceQueue::Stats workers;  // all zero when networks run on the callers' threads
  };
  std::string render(const Gauges& gauges) const;

 private:
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> counts{};  // per bucket, not cumulative
    std::uint64_t count = 0;
    double sum = 0.0;
    void observe(double seconds);
  };

  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::string, Histogram> request_seconds_;  // by route
  std::map<std::string, Histogram> stage_seconds_;    // by stage
  std::atomic<std::int64_t> in_flight_{0};
};

// Escapes a label value: backslash, double quote and newline.
std::string prometheus_label(const std::string& value);

}  // namespace grasp::api
