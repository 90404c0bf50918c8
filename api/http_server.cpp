#include "http_server.h"

#include <httplib.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "access_control.h"
#include "handlers.h"
#include "http_errors.h"
#include "http_util.h"
#include "log.h"
#include "static_files.h"

namespace grasp::api {
namespace {

// Who may call a route: public routes never need a key; open routes (reads) need the read or
// the admin key only when --read-key is set; writes need the admin key (--api-key) when set.
// On the Label Studio routes, --label-studio-basic-auth's user and password count as the admin
// key, and the key may also come as "Token <key>", the scheme Label Studio itself uses.
enum class Access { kPublic, kOpen, kWrite };

struct Route {
  const char* method;
  const char* pattern;
  Handler handler;
  Access access;
};

// The name segment: anything but a slash (httplib 0.11 has no "/:name" parameters).
#define NAME "([^/]+)"

const Route kRoutes[] = {
    {"GET", "/health", get_health, Access::kPublic},
    {"GET", "/metrics", get_metrics, Access::kOpen},
    {"GET", "/v1/grasp-types", get_grasp_types, Access::kOpen},
    {"GET", "/v1/models", get_models, Access::kOpen},
    {"POST", "/v1/recognize", post_recognize, Access::kOpen},
    {"GET", "/v1/objects", list_objects, Access::kOpen},
    {"GET", "/v1/objects/" NAME, get_object, Access::kOpen},
    {"PUT", "/v1/objects/" NAME, put_object, Access::kWrite},
    {"DELETE", "/v1/objects/" NAME, delete_object, Access::kWrite},
    {"POST", "/v1/objects/" NAME "/observations", post_observations, Access::kWrite},
    {"GET", "/v1/affordances.csv", get_affordance_csv, Access::kOpen},
    {"PUT", "/v1/affordances.csv", put_affordance_csv, Access::kWrite},
    {"POST", "/v1/objects/" NAME "/rebuild", post_rebuild, Access::kWrite},
    {"POST", "/v1/annotations", post_annotation, Access::kWrite},
    {"GET", "/v1/annotations", list_annotations, Access::kOpen},
    {"GET", "/v1/annotations/(\\d+)", get_annotation, Access::kOpen},
    {"DELETE", "/v1/annotations/(\\d+)", delete_annotation, Access::kWrite},
    {"GET", "/v1/models/prior", get_prior, Access::kOpen},
    {"PUT", "/v1/models/prior", put_prior, Access::kWrite},
    {"DELETE", "/v1/models/prior", delete_prior, Access::kWrite},
    {"POST", "/v1/models/train", post_train, Access::kWrite},
    {"GET", "/v1/models/train", get_train, Access::kOpen},
    {"POST", "/v1/evaluate", post_evaluate, Access::kOpen},
    {"GET", "/openapi.json", get_openapi, Access::kOpen},
    // The Open Inference Protocol v2 (KServe / Triton REST); errors there are {"error": "..."}.
    {"GET", "/v2", oip_server_metadata, Access::kOpen},
    {"GET", "/v2/health/live", oip_live, Access::kPublic},
    {"GET", "/v2/health/ready", oip_ready, Access::kPublic},
    {"GET", "/v2/models/" NAME, oip_model_metadata, Access::kOpen},
    {"GET", "/v2/models/" NAME "/ready", oip_model_ready, Access::kOpen},
    {"POST", "/v2/models/" NAME "/infer", oip_infer, Access::kOpen},
    // The Label Studio ML backend.
    {"GET", "/ls/health", ls_health, Access::kPublic},
    {"GET", "/ls/", ls_health, Access::kPublic},
    {"POST", "/ls/setup", ls_setup, Access::kOpen},
    {"POST", "/ls/predict", ls_predict, Access::kOpen},
    {"POST", "/ls/webhook", ls_webhook, Access::kWrite},
    {"POST", "/ls/train", ls_train, Access::kWrite},
};

#undef NAME

// The route a worker thread is answering, and when it started, for the metrics and the log
// line. httplib runs pre-routing, the handler and the logger of one request on one thread.
struct RequestTrace {
  const char* route = nullptr;
  std::chrono::steady_clock::time_point start{};
  double seconds = 0.0;  // set when the response is complete, for the log line
  std::string error;     // the message of an error response, for the log line
};
thread_local RequestTrace trace;

bool is_label_studio_path(const std::string& path) { return path.rfind("/ls/", 0) == 0; }

// The challenge a 401 carries: Label Studio's clients answer only a Basic one.
std::string challenge(const httplib::Request& request) {
  return is_label_studio_path(request.path) ? "Basic realm=\"grasp-server\""
                                            : "Bearer realm=\"grasp-server\"";
}

// The /v1 shape everywhere, except on the paths of a protocol that defines its own.
void send_error(httplib::Response& response, ErrorCode code, const std::string& message,
                const httplib::Request& request, int retry_after_seconds = 0) {
  response.status = http_status(code);
  if (code == ErrorCode::kUnauthorized) response.set_header("WWW-Authenticate", challenge(request));
  if (code == ErrorCode::kUnavailable) {
    response.set_header("Retry-After", std::to_string(std::max(1, retry_after_seconds)));
  }
  trace.error = message;
  const std::string body =
      is_oip_path(request.path) ? oip_error_body(message) : error_body(code, message);
  response.set_content(body, "application/json");
}

// Throws unauthorized unless the request carries a key that `access` accepts.
void authorize(Access access, const ServerOptions& options, const httplib::Request& request) {
  if (access == Access::kPublic) return;
  const std::string header = request.get_header_value("Authorization");
  const bool label_studio = is_label_studio_path(request.path);
  std::optional<std::string> key = bearer_key(header);
  if (!key && label_studio) key = token_key(header);
  const bool admin =
      (key && same_secret(*key, options.api_key)) ||
      (label_studio && !options.label_studio.basic_auth.empty() &&
       same_secret(basic_credentials(header).value_or(""), options.label_studio.basic_auth));
  const char* how = label_studio ? "HTTP Basic with --label-studio-basic-auth, or the header "
                                   "\"Authorization: Bearer <key>\""
                                 : "the header \"Authorization: Bearer <key>\"";
  if (access == Access::kWrite) {
    if (admin ||
        (options.api_key.empty() && (!label_studio || options.label_studio.basic_auth.empty()))) {
      return;
    }
    throw Error(ErrorCode::kUnauthorized,
                std::string("this write needs ") + how + " with the --api-key");
  }
  const bool keyed =
      !options.read_key.empty() || (label_studio && !options.label_studio.basic_auth.empty());
  if (!keyed || admin || (key && same_secret(*key, options.read_key))) return;
  throw Error(ErrorCode::kUnauthorized,
              std::string("this read needs ") + how + " with the --read-key or the --api-key");
}

// More parts than any form of ours needs (kMaxBatch images plus a few fields).
constexpr std::size_t kMaxMultipartParts = 64;

constexpr const char* kCorsMethods = "GET, POST, PUT, DELETE, OPTIONS";
constexpr const char* kCorsHeaders =
    "Authorization, Content-Type, If-Match, If-None-Match, X-Request-Id";

// Bodies for statuses httplib produces itself (no route, body over the limit, bad request line).
std::string library_error_message(int status, const httplib::Request& request,
                                  const ServerOptions& options) {
  switch (status) {
    case 404:
      return "no route " + request.method + " " + request.path;
    case 413:
      return "the request body is over " + std::to_string(options.max_body_bytes >> 20) +
             " MiB; raise it with --max-body-mb";
    case 400:
      return "the HTTP request is malformed (a POST or PUT without a body still needs "
             "\"Content-Length: 0\"; with curl, add -d '')";
    default:
      return "HTTP status " + std::to_string(status);
  }
}

}  // namespace

std::vector<RouteInfo> registered_routes() {
  std::vector<RouteInfo> out;
  for (const Route& route : kRoutes) {
    out.push_back({route.method, route.pattern, route.access == Access::kWrite});
  }
  return out;
}

HttpServer::HttpServer(Services services, ServerOptions options)
    : services_(services),
      options_(std::move(options)),
      server_(std::make_unique<httplib::Server>()) {
  register_routes();
}

HttpServer::~HttpServer() = default;

void HttpServer::set_readiness(Readiness readiness, std::string detail) {
  std::lock_guard<std::mutex> lock(readiness_mutex_);
  readiness_ = readiness;
  readiness_detail_ = std::move(detail);
}

std::pair<Readiness, std::string> HttpServer::readiness() const {
  std::lock_guard<std::mutex> lock(readiness_mutex_);
  return {readiness_, readiness_detail_};
}

void HttpServer::register_routes() {
  context_.reset(new Context{services_.recognition, services_.affordances, services_.annotations,
                             services_.training, services_.priors, options_,
                             [this] { return readiness(); }, metrics_,
                             [this] { return gauges(); }});
  for (const Route& route : kRoutes) {
    const Route r = route;
    httplib::Server::Handler handler = [this, r](const httplib::Request& request,
                                                 httplib::Response& response) {
      trace.route = r.pattern;
      metrics_.request_started();
      struct Finished {
        Metrics& metrics;
        ~Finished() { metrics.request_finished(); }
      } finished{metrics_};
      authorize(r.access, options_, request);
      if (request.files.size() > kMaxMultipartParts) {
        throw Error(ErrorCode::kTooLarge, "the form has " + std::to_string(request.files.size()) +
                                              " parts; at most " +
                                              std::to_string(kMaxMultipartParts) + " are read");
      }
      r.handler(*context_, request, response);
    };
    const std::string method = r.method;
    if (method == "GET") server_->Get(r.pattern, handler);
    if (method == "POST") server_->Post(r.pattern, handler);
    if (method == "PUT") server_->Put(r.pattern, handler);
    if (method == "DELETE") server_->Delete(r.pattern, handler);
  }
  server_->set_exception_handler([](const httplib::Request& request, httplib::Response& response,
                                    std::exception_ptr exception) {
    try {
      std::rethrow_exception(exception);
    } catch (const Error& e) {
      send_error(response, e.code(), e.what(), request, e.retry_after_seconds());
    } catch (const nlohmann::json::exception& e) {
      // A field of the wrong type, met while a handler decodes the body.
      send_error(response, ErrorCode::kInvalidInput, std::string("bad JSON field: ") + e.what(),
                 request);
    } catch (const std::bad_alloc&) {
      send_error(response, ErrorCode::kTooLarge, "the request needs more memory than we have",
                 request);
    } catch (const std::exception& e) {
      send_error(response, ErrorCode::kInternal, e.what(), request);
    } catch (...) {
      send_error(response, ErrorCode::kInternal, "unknown error", request);
    }
  });
  // Only fills in statuses that httplib set without a body; never rewrites one already written.
  const httplib::Server::HandlerWithResponse fill_in_error = [this](const httplib::Request& request,
                                                                    httplib::Response& response) {
    if (!response.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const int status = response.status;
    send_error(response, code_for_status(status), library_error_message(status, request, options_),
               request);
    response.status = status;
    return httplib::Server::HandlerResponse::Handled;
  };
  server_->set_error_handler(fill_in_error);
  server_->set_pre_routing_handler(
      [this](const httplib::Request& request, httplib::Response& response) {
        trace = {nullptr, std::chrono::steady_clock::now(), 0.0, {}};
        const std::string client_id = request.get_header_value("X-Request-Id");
        response.set_header("X-Request-Id",
                            is_sane_request_id(client_id) ? client_id : new_request_id());
        const std::string origin = request.get_header_value("Origin");
        if (origin_allowed(options_.cors_origins, origin)) {
          response.set_header("Access-Control-Allow-Origin", origin);
          response.set_header("Vary", "Origin");
          response.set_header("Access-Control-Expose-Headers", "ETag, X-Request-Id, Retry-After");
          // A preflight carries no credentials, so it is answered before any key is asked for.
          if (request.method == "OPTIONS") {
            trace.route = "preflight";
            response.status = 204;
            response.set_header("Access-Control-Allow-Methods", kCorsMethods);
            response.set_header("Access-Control-Allow-Headers", kCorsHeaders);
            response.set_header("Access-Control-Max-Age", "600");
            return httplib::Server::HandlerResponse::Handled;
          }
        }
        if (draining_) {
          trace.route = "draining";
          send_error(response, ErrorCode::kUnavailable,
                     "the server is shutting down; retry on another instance", request);
          response.set_header("Connection", "close");
          return httplib::Server::HandlerResponse::Handled;
        }
        return httplib::Server::HandlerResponse::Unhandled;
      });
  // Runs once the status and body are final and before they are sent, so a client that has its
  // answer also sees it counted.
  server_->set_post_routing_handler([this](const httplib::Request& request,
                                           httplib::Response& response) {
    // Requests httplib answered before routing (a malformed line, a body over the limit).
    if (!response.has_header("X-Request-Id")) response.set_header("X-Request-Id", new_request_id());
    const bool routed = trace.start != std::chrono::steady_clock::time_point{};
    const double seconds =
        routed
            ? std::chrono::duration<double>(std::chrono::steady_clock::now() - trace.start).count()
            : 0.0;
    const char* route = trace.route ? trace.route : routed ? "unmatched" : "unrouted";
    metrics_.record_request(request.method, route, response.status, seconds);
    trace.route = nullptr;
    trace.start = {};
    trace.seconds = seconds;
  });
  server_->set_logger([](const httplib::Request& request, const httplib::Response& response) {
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.1f", trace.seconds * 1000.0);
    std::vector<LogField> fields = {{"id", response.get_header_value("X-Request-Id")},
                                    {"method", request.method},
                                    {"path", request.path},
                                    {"status", std::to_string(response.status), true},
                                    {"ms", ms, true}};
    if (!trace.error.empty()) fields.push_back({"error", trace.error});
    log_event(response.status >= 500 ? "error" : "info", "request", fields);
    trace.seconds = 0.0;
    trace.error.clear();
  });
  server_->set_payload_max_length(options_.max_body_bytes);
  server_->set_tcp_nodelay(true);
  server_->set_read_timeout(30);
  server_->set_write_timeout(30);
  // httplib holds a thread for each open keep-alive connection, and a browser opens six. The
  // inference workers bound the networks; the HTTP pool is larger than workers plus queue, so
  // every recognition that could be queued reaches the queue (and is answered 503 past it)
  // while cheap requests still find a thread. Idle connections are let go after two seconds.
  const std::size_t workers = options_.threads + options_.queue + 16;
  server_->new_task_queue = [workers] { return new httplib::ThreadPool(workers); };
  server_->set_keep_alive_timeout(2);
  // httplib closes a keep-alive connection after 5 requests by default, so a robot or a
  // labelling tool reconnected every fifth request.
  server_->set_keep_alive_max_count(10000);
  // Our own file handler, not set_mount_point (whose stat() follows symlinks out of the
  // folder): every path is realpath()ed and must stay under the folder. Registered last, so
  // every route above wins; what it cannot serve is the usual 404.
  server_->Get("/(.*)", [this](const httplib::Request& request, httplib::Response& response) {
    trace.route = "static";
    const std::optional<std::string> file =
        options_.static_dir.empty() ? std::nullopt
                                    : resolve_static_file(options_.static_dir, request.path);
    if (!file) {
      trace.route = nullptr;
      throw Error(ErrorCode::kNotFound, "no route " + request.method + " " + request.path);
    }
    std::ifstream in(*file, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    response.status = 200;
    response.set_content(body.str(), static_content_type(*file));
  });
}

int HttpServer::bind(const std::string& host, int port) {
  const bool bound =
      port == 0 ? (port = server_->bind_to_any_port(host)) > 0 : server_->bind_to_port(host, port);
  if (!bound) {
    throw Error(ErrorCode::kUnavailable, "cannot listen on " + host + ":" + std::to_string(port) +
                                             " (in use, or not an address of this machine)");
  }
  return port;
}

void HttpServer::listen() { server_->listen_after_bind(); }
void HttpServer::stop() { server_->stop(); }

void HttpServer::drain(std::chrono::milliseconds timeout) {
  draining_ = true;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (metrics_.in_flight() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  server_->stop();
}

Metrics::Gauges HttpServer::gauges() const {
  Metrics::Gauges out;
  out.affordance_revision = services_.affordances.revision();
  out.model_load_seconds = model_load_seconds_;
  out.ready = readiness().first == Readiness::kReady && !draining_;
  out.draining = draining_;
  out.workers = services_.recognition.worker_stats();
  return out;
}
bool HttpServer::is_running() const { return server_->is_running(); }

}  // namespace grasp::api
