#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "affordance_service.h"
#include "annotation_service.h"
#include "label_studio_service.h"
#include "metrics.h"
#include "prior_service.h"
#include "recognition_service.h"
#include "training_service.h"
#include "video_recognition.h"

namespace grasp::api {

struct Context;
struct Route;
class ConnectionLoop;
class Router;
struct RequestHead;
struct Refusal;

// The Label Studio ML backend under /ls (label_studio_handlers.cpp).
struct LabelStudioOptions {
  std::string url;    // Label Studio's base URL; relative task image URLs (/data/...) join it
  std::string token;  // sent to that URL only: "Token <token>", or a personal access token's
                      // exchanged access token as "Bearer <access>"
  std::string object_field = "object";  // the task data field naming the object
  std::string basic_auth;  // "user:pass": HTTP Basic accepted (and required) on /ls routes
  // "HOST[:PORT]" entries task images may also come from (presigned storage, say); no other
  // host but `url`'s is ever fetched.
  std::vector<std::string> image_hosts;
};

struct ServerOptions {
  std::string api_key;   // when set, writes need "Authorization: Bearer <key>"
  std::string read_key;  // when set, reads need it or the api_key; /health stays open
  std::vector<std::string> cors_origins;  // origins answered with CORS headers; empty: no CORS
  std::size_t max_body_bytes = 32u << 20;
  std::string static_dir;    // served at /; empty to serve nothing
  std::size_t threads = 2;   // inference workers
  std::size_t queue = 32;    // images that may wait for them
  bool keep_images = false;  // store annotated images, not only their hashes
  LabelStudioOptions label_studio;
  std::size_t max_connections = 1024;
  std::chrono::seconds keep_alive{15};       // a connection's idle time between requests
  std::chrono::seconds request_timeout{10};  // for the headers; the body gets more by its size
};

// The services the API calls; each outlives the server.
struct Services {
  const ServingModelSlot& serving;
  RecognitionService& recognition;
  VideoRecognitionService& video;
  AffordanceService& affordances;
  AnnotationService& annotations;
  TrainingService& training;
  PriorService& priors;
  LabelStudioService& label_studio;
};

// A route of the table: method, httplib regex pattern, whether --api-key guards it (a write),
// and whether it is public (never needs a key); the others are reads, keyed by --read-key.
struct RouteInfo {
  std::string method;
  std::string pattern;
  bool needs_key = false;
  bool is_public = false;
  // Whether the server refuses a query parameter not in `query` (comma-separated); when not, the
  // handler checks its fields itself, or the path is a protocol's.
  bool checks_query = true;
  std::string query;
  bool conditional = false;  // a write that takes If-Match; on other writes a tag is 412
};

// Whether the (percent-decoded) `path` matches a route pattern of the table, whose segments are
// literal, "([^/]+)" (any one segment) or "(\\d+)" (digits). Without std::regex, which recurses
// once per character: this runs on the connection's thread, before the request is accepted.
bool matches_route_pattern(std::string_view pattern, std::string_view path);

// Every route the server registers, in table order (the static files mounted at / excluded).
std::vector<RouteInfo> registered_routes();

// The state GET /health reports.
enum class Readiness { kLoading, kReady, kFailed };

// The HTTP API. Routes, auth and the error mapping live here; work is done by the services.
class HttpServer {
 public:
  HttpServer(Services services, ServerOptions options);
  ~HttpServer();

  void set_readiness(Readiness readiness, std::string detail = "");
  // The state and a line saying why (the model being loaded, or the load error).
  std::pair<Readiness, std::string> readiness() const;

  // Binds to host:port (port 0 picks a free one) and returns the port; unavailable on failure.
  int bind(const std::string& host, int port);
  // Serves until stop(); call after bind(). A stop() before it makes it return at once.
  void listen();
  void stop();
  bool is_running() const;
  // Graceful stop: new requests get 503 while those in flight finish (up to `timeout`), then
  // stop(). /health answers 503 meanwhile, so a load balancer takes the server out. Connections
  // with no request in progress are closed at once: a slow client never holds the drain up.
  // Requests still running kAbandonGrace (or a quarter of `timeout`) before the deadline are told
  // they are abandoned: a video stops at its next frame.
  void drain(std::chrono::milliseconds timeout);
  // How long before a drain's deadline the requests still running are told they are abandoned.
  static constexpr std::chrono::seconds kAbandonGrace{2};
  bool draining() const { return draining_; }

  void set_model_load_seconds(double seconds) { model_load_seconds_ = seconds; }
  Metrics& metrics() { return metrics_; }

 private:
  // The route table, error responses, per-request hooks and static files, in httplib's order.
  void register_routes();
  void register_route(const Route& route);
  void register_error_responses();
  void register_request_hooks();
  void register_static_files();
  Metrics::Gauges gauges() const;
  std::optional<Refusal> check_head(const RequestHead& head) const;
  std::string render_refusal(const Refusal& refusal, const RequestHead* head, bool close);

  Services services_;
  ServerOptions options_;
  mutable std::mutex readiness_mutex_;
  Readiness readiness_ = Readiness::kLoading;
  std::string readiness_detail_;
  Metrics metrics_;
  std::atomic<bool> draining_{false};
  // Requests between their body's arrival and their response's last byte handed to the socket:
  // what a drain waits for. It covers the metrics' in-flight count, which ends when the handler
  // returns, before the response is sent.
  std::atomic<int> answering_{0};
  std::atomic<double> model_load_seconds_{0.0};
  std::unique_ptr<Context> context_;
  std::unique_ptr<Router> router_;        // routes and handlers (cpp-httplib)
  std::unique_ptr<ConnectionLoop> loop_;  // sockets, framing, deadlines
};

}  // namespace grasp::api
