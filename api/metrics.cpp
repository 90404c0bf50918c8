#include "metrics.h"

#include <sstream>

namespace grasp::api {
namespace {

void write_histogram(std::ostringstream& out, const std::string& name, const std::string& label,
                     const std::string& value, const std::array<std::uint64_t, 12>& counts,
                     std::uint64_t count, double sum) {
  const std::string prefix =
      name + "_bucket{" + label + "=\"" + prometheus_label(value) + "\",le=\"";
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < Metrics::kBuckets.size(); ++i) {
    cumulative += counts[i];
    out << prefix << Metrics::kBuckets[i] << "\"} " << cumulative << "\n";
  }
  out << prefix << "+Inf\"} " << count << "\n";
  out << name << "_sum{" << label << "=\"" << prometheus_label(value) << "\"} " << sum << "\n";
  out << name << "_count{" << label << "=\"" << prometheus_label(value) << "\"} " << count << "\n";
}

// A method label from a fixed set: the method is the client's token, and one series per token
// would let any client, with no key, grow /metrics (and the server's memory) without bound.
std::string method_label(const std::string& method) {
  for (const char* known : {"GET", "HEAD", "POST", "PUT", "DELETE", "OPTIONS", "PATCH", "-"}) {
    if (method == known) return method;
  }
  return "other";
}

}  // namespace

std::string prometheus_label(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

void Metrics::Histogram::observe(double seconds) {
  for (std::size_t i = 0; i < kBuckets.size(); ++i) {
    if (seconds <= kBuckets[i]) {
      ++counts[i];
      break;
    }
  }
  ++count;
  sum += seconds;
}

void Metrics::record_request(const std::string& method, const std::string& route, int status,
                             double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++requests_[{method_label(method), route, status}];
  request_seconds_[route].observe(seconds);
}

void Metrics::record_stage(const std::string& stage, double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  stage_seconds_[stage].observe(seconds);
}

std::string Metrics::render(const Gauges& gauges) const {
  std::ostringstream out;
  std::lock_guard<std::mutex> lock(mutex_);
  out << "# HELP grasp_http_requests_total HTTP requests answered, by method, route and status.\n"
      << "# TYPE grasp_http_requests_total counter\n";
  for (const auto& [key, count] : requests_) {
    const auto& [method, route, status] = key;
    out << "grasp_http_requests_total{method=\"" << prometheus_label(method) << "\",route=\""
        << prometheus_label(route) << "\",status=\"" << status << "\"} " << count << "\n";
  }
  out << "# HELP grasp_http_request_duration_seconds Time from routing to the response, by route.\n"
      << "# TYPE grasp_http_request_duration_seconds histogram\n";
  for (const auto& [route, h] : request_seconds_) {
    write_histogram(out, "grasp_http_request_duration_seconds", "route", route, h.counts, h.count,
                    h.sum);
  }
  out << "# HELP grasp_recognition_stage_seconds Time per stage of a recognition.\n"
      << "# TYPE grasp_recognition_stage_seconds histogram\n";
  for (const auto& [stage, h] : stage_seconds_) {
    write_histogram(out, "grasp_recognition_stage_seconds", "stage", stage, h.counts, h.count,
                    h.sum);
  }
  out << "# HELP grasp_http_requests_in_flight Requests being handled now.\n"
      << "# TYPE grasp_http_requests_in_flight gauge\n"
      << "grasp_http_requests_in_flight " << in_flight_.load() << "\n"
      << "# HELP grasp_model_load_seconds Time the model took to load (0 until loaded).\n"
      << "# TYPE grasp_model_load_seconds gauge\n"
      << "grasp_model_load_seconds " << gauges.model_load_seconds << "\n"
      << "# HELP grasp_affordance_revision Revision of the affordance database.\n"
      << "# TYPE grasp_affordance_revision gauge\n"
      << "grasp_affordance_revision " << gauges.affordance_revision << "\n"
      << "# HELP grasp_ready 1 when the model is loaded and requests are served.\n"
      << "# TYPE grasp_ready gauge\n"
      << "grasp_ready " << (gauges.ready ? 1 : 0) << "\n"
      << "# HELP grasp_draining 1 after SIGTERM, while in-flight requests finish.\n"
      << "# TYPE grasp_draining gauge\n"
      << "grasp_draining " << (gauges.draining ? 1 : 0) << "\n";
  const InferenceQueue::Stats& w = gauges.workers;
  out << "# HELP grasp_inference_workers Threads running the networks (--threads).\n"
      << "# TYPE grasp_inference_workers gauge\n"
      << "grasp_inference_workers " << w.workers << "\n"
      << "# HELP grasp_inference_workers_busy Workers running a network now.\n"
      << "# TYPE grasp_inference_workers_busy gauge\n"
      << "grasp_inference_workers_busy " << w.running << "\n"
      << "# HELP grasp_inference_queue_depth Images waiting for a worker.\n"
      << "# TYPE grasp_inference_queue_depth gauge\n"
      << "grasp_inference_queue_depth " << w.waiting << "\n"
      << "# HELP grasp_inference_queue_capacity Images that may wait (--queue).\n"
      << "# TYPE grasp_inference_queue_capacity gauge\n"
      << "grasp_inference_queue_capacity " << w.capacity << "\n"
      << "# HELP grasp_inference_rejected_total Images refused with 503 because the queue was "
         "full.\n"
      << "# TYPE grasp_inference_rejected_total counter\n"
      << "grasp_inference_rejected_total " << w.rejected << "\n"
      << "# HELP grasp_inference_completed_total Images the workers have run.\n"
      << "# TYPE grasp_inference_completed_total counter\n"
      << "grasp_inference_completed_total " << w.completed << "\n";
  return out.str();
}

}  // namespace grasp::api
