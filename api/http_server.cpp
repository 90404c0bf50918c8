#include "http_server.h"

#include <httplib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string_view>
#include <thread>
#include <vector>

#include "access_control.h"
#include "connection_loop.h"
#include "handlers.h"
#include "http_errors.h"
#include "http_util.h"
#include "json_codec.h"
#include "log.h"
#include "multipart_check.h"
#include "request_head.h"
#include "static_files.h"

namespace grasp::api {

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
  // The query parameters the route reads, comma-separated; any other is refused, so that a
  // misspelt filter ("?subjet=3") is not taken for none. kUncheckedQuery: the handler refuses
  // unknown fields itself (they may also come as form parts or JSON keys), or the query is ignored:
  // a protocol's paths, whose clients are not ours to refuse, and the probes and the document,
  // which read nothing a cache-buster or a scraper's params could change.
  const char* query = "";
  // A write made only while If-Match holds (the object, task or table has an ETag). On any other
  // write an If-Match other than * is 412: nothing there has the ETag it names (RFC 9110 13.1.1),
  // and going ahead would make unconditionally a write its client meant to be conditional.
  bool conditional = false;
};

namespace {

// The name segment: anything but a slash (httplib 0.11 has no "/:name" parameters).
#define NAME "([^/]+)"

constexpr const char* kUncheckedQuery = nullptr;

// What a page of an allowed origin may read of an answer besides the basic headers: the ETag it
// sends back, the request id, when to retry, and where a 201 put what it made.
constexpr const char* kExposedHeaders = "ETag, X-Request-Id, Retry-After, Location";

const Route kRoutes[] = {
    {"GET", "/health", get_health, Access::kPublic, kUncheckedQuery},
    {"GET", "/metrics", get_metrics, Access::kOpen, kUncheckedQuery},
    {"GET", "/v1/grasp-types", get_grasp_types, Access::kOpen},
    {"GET", "/v1/models", get_models, Access::kOpen},
    {"POST", "/v1/recognize", post_recognize, Access::kOpen, kUncheckedQuery},
    {"POST", "/v1/recognize/video", post_recognize_video, Access::kOpen, kUncheckedQuery},
    {"GET", "/v1/objects", list_objects, Access::kOpen, "limit=1..10000,offset=0..1073741824"},
    {"GET", "/v1/objects/" NAME, get_object, Access::kOpen},
    {"PUT", "/v1/objects/" NAME, put_object, Access::kWrite, "", true},
    {"DELETE", "/v1/objects/" NAME, delete_object, Access::kWrite, "", true},
    {"POST", "/v1/objects/" NAME "/observations", post_observations, Access::kWrite, "", true},
    {"GET", "/v1/objects/" NAME "/tasks/" NAME, get_task, Access::kOpen},
    {"PUT", "/v1/objects/" NAME "/tasks/" NAME, put_task, Access::kWrite, "", true},
    {"DELETE", "/v1/objects/" NAME "/tasks/" NAME, delete_task, Access::kWrite, "", true},
    {"POST", "/v1/objects/" NAME "/tasks/" NAME "/observations", post_task_observations,
     Access::kWrite, "", true},
    {"POST", "/v1/instructions/parse", post_parse_instruction, Access::kOpen},
    {"GET", "/v1/affordances.csv", get_affordance_csv, Access::kOpen,
     "affordance=varied|uniform,layout=reference|tasks"},
    {"PUT", "/v1/affordances.csv", put_affordance_csv, Access::kWrite, "replace=false|true", true},
    {"POST", "/v1/objects/" NAME "/rebuild", post_rebuild, Access::kWrite, "", true},
    {"POST", "/v1/annotations", post_annotation, Access::kWrite, kUncheckedQuery},
    {"POST", "/v1/annotations/video", post_annotation_video, Access::kWrite, kUncheckedQuery},
    {"GET", "/v1/annotations", list_annotations, Access::kOpen,
     "object,subject[],exclude_subject[],source[],purpose[],limit=1..10000,offset=0..1073741824"},
    {"GET", "/v1/annotations/(\\d+)", get_annotation, Access::kOpen},
    {"DELETE", "/v1/annotations/(\\d+)", delete_annotation, Access::kWrite},
    {"GET", "/v1/models/prior", get_prior, Access::kOpen},
    {"PUT", "/v1/models/prior", put_prior, Access::kWrite},
    {"DELETE", "/v1/models/prior", delete_prior, Access::kWrite},
    {"POST", "/v1/models/train", post_train, Access::kWrite},
    {"GET", "/v1/models/train", get_train, Access::kOpen},
    {"DELETE", "/v1/models/head", delete_head, Access::kWrite},
    {"POST", "/v1/evaluate", post_evaluate, Access::kOpen, "format=json|text"},
    {"GET", "/openapi.json", get_openapi, Access::kOpen, kUncheckedQuery},
    // The Open Inference Protocol v2 (KServe / Triton REST); errors there are {"error": "..."}.
    {"GET", "/v2", oip_server_metadata, Access::kOpen, kUncheckedQuery},
    {"GET", "/v2/", oip_server_metadata, Access::kOpen, kUncheckedQuery},
    {"GET", "/v2/health/live", oip_live, Access::kPublic, kUncheckedQuery},
    {"GET", "/v2/health/ready", oip_ready, Access::kPublic, kUncheckedQuery},
    {"GET", "/v2/models/" NAME, oip_model_metadata, Access::kOpen, kUncheckedQuery},
    {"GET", "/v2/models/" NAME "/ready", oip_model_ready, Access::kOpen, kUncheckedQuery},
    {"POST", "/v2/models/" NAME "/infer", oip_infer, Access::kOpen, kUncheckedQuery},
    // A version is digits, as Triton numbers them; only the serving one answers.
    {"GET", "/v2/models/" NAME "/versions/(\\d+)", oip_model_metadata, Access::kOpen,
     kUncheckedQuery},
    {"GET", "/v2/models/" NAME "/versions/(\\d+)/ready", oip_model_ready, Access::kOpen,
     kUncheckedQuery},
    {"POST", "/v2/models/" NAME "/versions/(\\d+)/infer", oip_infer, Access::kOpen,
     kUncheckedQuery},
    // The Label Studio ML backend.
    {"GET", "/ls/health", ls_health, Access::kPublic, kUncheckedQuery},
    {"GET", "/ls/", ls_health, Access::kPublic, kUncheckedQuery},
    {"POST", "/ls/setup", ls_setup, Access::kOpen, kUncheckedQuery},
    {"POST", "/ls/predict", ls_predict, Access::kOpen, kUncheckedQuery},
    {"POST", "/ls/webhook", ls_webhook, Access::kWrite, kUncheckedQuery},
    {"POST", "/ls/train", ls_train, Access::kWrite, kUncheckedQuery},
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
std::string challenge(const std::string& path) {
  return is_label_studio_path(path) ? "Basic realm=\"grasp-server\""
                                    : "Bearer realm=\"grasp-server\"";
}

// The /v1 shape everywhere, except on the paths of a protocol that defines its own.
void send_error(httplib::Response& response, ErrorCode code, const std::string& message,
                const httplib::Request& request, int retry_after_seconds = 0, int status = 0) {
  response.status = status ? status : http_status(code);
  if (code == ErrorCode::kUnauthorized) {
    response.set_header("WWW-Authenticate", challenge(request.path));
  }
  if (code == ErrorCode::kUnavailable) {
    response.set_header("Retry-After", std::to_string(std::max(1, retry_after_seconds)));
  }
  trace.error = bounded_message(message);
  const std::string body = is_oip_path(request.path) ? oip_error_body(message)
                                                     : error_body(code, message, response.status);
  response.set_content(body, "application/json");
}

// Throws unauthorized unless the request, by its path and Authorization header, carries a key
// that `access` accepts.
void authorize(Access access, const ServerOptions& options, const std::string& path,
               const std::string& header) {
  if (access == Access::kPublic) return;
  const bool label_studio = is_label_studio_path(path);
  std::optional<std::string> key = bearer_key(header);
  if (!key && label_studio) key = token_key(header);
  const bool basic = label_studio && !options.label_studio.basic_auth.empty();
  const bool admin = (key && same_secret(*key, options.api_key)) ||
                     (basic && same_secret(basic_credentials(header).value_or(""),
                                           options.label_studio.basic_auth));
  // Names only the ways this server accepts: a key it was not given is no way in.
  const auto needs = [&](const char* what, const std::string& keys) {
    std::string how = basic ? "HTTP Basic with the --label-studio-basic-auth credentials" : "";
    if (!keys.empty()) {
      how += std::string(how.empty() ? "" : ", or ") +
             "the header \"Authorization: Bearer <key>\"" +
             (label_studio ? " (or Token <key>)" : "") + " with " + keys;
    }
    return Error(ErrorCode::kUnauthorized, std::string("this ") + what + " needs " + how);
  };
  const std::string api_key = options.api_key.empty() ? "" : "the --api-key";
  if (access == Access::kWrite) {
    if (admin || (options.api_key.empty() && !basic)) return;
    throw needs("write", api_key);
  }
  const bool keyed = !options.read_key.empty() || basic;
  if (!keyed || admin || (key && same_secret(*key, options.read_key))) return;
  const std::string read_key = options.read_key.empty() ? "" : "the --read-key";
  throw needs("read", read_key.empty() || api_key.empty() ? read_key + api_key
                                                          : read_key + " or " + api_key);
}

// The methods the route table serves `path` with (HEAD beside GET), as an Allow header lists
// them; empty when it serves the path with none.
std::string allowed_methods(const std::string& path) {
  std::string allow;
  for (const char* method : {"GET", "POST", "PUT", "DELETE"}) {
    for (const Route& route : kRoutes) {
      if (route.method == std::string_view(method) && matches_route_pattern(route.pattern, path)) {
        allow += std::string(allow.empty() ? "" : ", ") + method +
                 (std::string_view(method) == "GET" ? ", HEAD" : "");
        break;
      }
    }
  }
  return allow;
}

// The route of the table a request is for; nullptr when none (static files, or a 404).
const Route* route_for(const std::string& method, const std::string& path) {
  const std::string& as = method == "HEAD" ? std::string("GET") : method;
  for (const Route& route : kRoutes) {
    if (as == route.method && matches_route_pattern(route.pattern, path)) return &route;
  }
  return nullptr;
}

// A query parameter the route does not read is refused (Route::query says which it reads).
void refuse_unknown_query(const Route& route, const httplib::Request& request) {
  if (route.query == kUncheckedQuery) return;
  const auto pairs = query_pairs(request);
  if (pairs.empty()) return;
  std::vector<std::string_view> known;
  for (const DeclaredParameter& declared : declared_parameters(route.query)) {
    known.push_back(declared.name);
  }
  if (known.empty()) {
    throw Error(ErrorCode::kInvalidInput, "unknown field \"" + pairs.front().first + "\" (" +
                                              route.method + " " + request.path +
                                              " reads no query parameters)");
  }
  for (const auto& [key, unused] : pairs) refuse_unknown_field(key, known);
}

void refuse_unheld_if_match(const Route& route, const httplib::Request& request) {
  if (route.conditional || std::string_view(route.method) == "GET") return;
  // Read as a conditional write reads it: one line, a tag the server writes (else 400).
  const Precondition::Kind kind = precondition_of(request).kind;
  if (kind == Precondition::Kind::kRevision) {
    throw Error(ErrorCode::kPreconditionFailed,
                std::string(route.method) + " " + request.path +
                    " has no ETag for If-Match to match, so the condition cannot hold; send the "
                    "write without it");
  }
  // What these requests act on exists (the annotation deleted, the prior, the training job, the
  // collection a label joins, the recognizer), so "only if nothing is there" is false (RFC 9110
  // 13.1.2).
  if (kind == Precondition::Kind::kAbsent) {
    throw Error(ErrorCode::kPreconditionFailed,
                std::string(route.method) + " " + request.path +
                    " acts on what is there (it has no ETag to be absent), so If-None-Match: * "
                    "cannot hold; send the request without it");
  }
}

// Only these routes read a multipart form. On another, the HTTP library would move its fields out
// of the body unread, and the handler would see an empty body: "send a JSON object", or worse,
// an optional body's defaults (POST /v1/models/train -F held_out=0.5 trained on the defaults).
bool reads_forms(const Route& route) {
  return route.handler == post_recognize || route.handler == post_recognize_video ||
         route.handler == post_annotation || route.handler == post_annotation_video;
}

void refuse_unread_form(const Route& route, const httplib::Request& request) {
  if (!request.is_multipart_form_data() || reads_forms(route)) return;
  throw Error(ErrorCode::kUnsupportedMedia,
              std::string(route.method) + " " + request.path +
                  " reads no multipart form: send the body its operation in /openapi.json "
                  "describes (JSON, or text/csv for the table)");
}

constexpr const char* kCorsMethods = "GET, POST, PUT, DELETE, OPTIONS";
constexpr const char* kCorsHeaders =
    "Authorization, Content-Type, If-Match, If-None-Match, X-Request-Id";

// Bodies for statuses httplib produces itself (no route, a bad request line or body).
// The writer of the request this thread answers, for handlers whose work is long (a video):
// they ask it whether the client is still there.
thread_local const ResponseWriter* tl_answering = nullptr;

struct AnsweringOn {
  explicit AnsweringOn(const ResponseWriter& writer) { tl_answering = &writer; }
  ~AnsweringOn() { tl_answering = nullptr; }
  AnsweringOn(const AnsweringOn&) = delete;
  AnsweringOn& operator=(const AnsweringOn&) = delete;
};

}  // namespace

std::function<bool()> abandonment_check() {
  const ResponseWriter* writer = tl_answering;
  if (writer == nullptr) return {};
  return [writer] { return writer->abandoned(); };
}

namespace {

std::string library_error_message(int status, const httplib::Request& request,
                                  const ServerOptions& options) {
  switch (status) {
    case 404:
      return "no route " + request.method + " " + request.path;
    case 413:
      return "the request body is over " + std::to_string(options.max_body_bytes >> 20) +
             " MiB; raise it with --max-body-mb";
    case 400:
      return "the request's body could not be read as its Content-Type says";
    case 414:
      return "the request line is too long; send long parameters in a body";
    case 431:
      return "a header line or the headers are too long";
    default:
      return "HTTP status " + std::to_string(status);
  }
}

const char* reason_phrase(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 413:
      return "Payload Too Large";
    case 414:
      return "URI Too Long";
    case 415:
      return "Unsupported Media Type";
    case 417:
      return "Expectation Failed";
    case 431:
      return "Request Header Fields Too Large";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    default:
      return status < 500 ? "Bad Request" : "Internal Server Error";
  }
}

// The one translation of a handler's exception into an error response: the project's Error by
// its code, the rest as the client's fault where it is (bad JSON, too large) or internal.
void send_exception(const httplib::Request& request, httplib::Response& response,
                    std::exception_ptr exception) {
  try {
    std::rethrow_exception(exception);
  } catch (const Error& e) {
    send_error(response, e.code(), e.what(), request, e.retry_after_seconds());
  } catch (const nlohmann::json::exception& e) {
    // A field of the wrong type, met while a handler decodes the body.
    send_error(response, ErrorCode::kInvalidInput, "bad JSON field: " + json_error_reason(e),
               request);
  } catch (const std::bad_alloc&) {
    send_error(response, ErrorCode::kTooLarge, "the request needs more memory than we have",
               request);
  } catch (const std::exception& e) {
    // A library's own words are for the log, not for the client.
    log_event(LogLevel::kError, "unexpected exception",
              {{"path", request.path}, {"what", e.what()}});
    send_error(response, ErrorCode::kInternal,
               "an unexpected error; the server log has its details", request);
  } catch (...) {
    send_error(response, ErrorCode::kInternal, "an unexpected error", request);
  }
}

// The log line of a finished request, with the time the post-routing hook measured.
void log_request(const httplib::Request& request, const httplib::Response& response) {
  char ms[32];
  std::snprintf(ms, sizeof ms, "%.1f", trace.seconds * 1000.0);
  std::vector<LogField> fields = {{"id", response.get_header_value("X-Request-Id")},
                                  {"method", request.method},
                                  {"path", request.path},
                                  {"status", std::to_string(response.status), true},
                                  {"ms", ms, true}};
  if (!trace.error.empty()) fields.push_back({"error", trace.error});
  log_event(response.status >= 500 ? LogLevel::kError : LogLevel::kInfo, "request", fields);
  trace.seconds = 0.0;
  trace.error.clear();
}

// Starts the request's trace and sets its id and CORS headers; true when the request is answered
// here (a CORS preflight, or 503 while draining).
bool answered_before_routing(const httplib::Request& request, httplib::Response& response,
                             const ServerOptions& options, bool draining) {
  trace = {nullptr, std::chrono::steady_clock::now(), 0.0, {}};
  const std::string client_id = request.get_header_value("X-Request-Id");
  response.set_header("X-Request-Id", is_sane_request_id(client_id) ? client_id : new_request_id());
  const std::string origin = request.get_header_value("Origin");
  // With CORS on, every answer depends on Origin (allowed or not, or none sent): a cache that
  // kept one without Access-Control-Allow-Origin must not give it to an allowed page.
  if (!options.cors_origins.empty()) response.set_header("Vary", "Origin");
  if (origin_allowed(options.cors_origins, origin)) {
    response.set_header("Access-Control-Allow-Origin", origin);
    response.set_header("Access-Control-Expose-Headers", kExposedHeaders);
    // A preflight carries no credentials, so it is answered before any key is asked for.
    if (request.method == "OPTIONS") {
      trace.route = "preflight";
      response.status = 204;
      response.set_header("Access-Control-Allow-Methods", kCorsMethods);
      response.set_header("Access-Control-Allow-Headers", kCorsHeaders);
      response.set_header("Access-Control-Max-Age", "600");
      return true;
    }
  }
  // Any other OPTIONS on a path of the API says which methods it takes (RFC 9110 9.3.7); a
  // browser's preflight without an allowed Origin gets no CORS headers, so it fails there.
  if (request.method == "OPTIONS") {
    if (request.path == "*") {  // the server as a whole: every method some route takes
      trace.route = "options";
      response.status = 204;
      response.set_header("Allow", "GET, HEAD, POST, PUT, DELETE, OPTIONS");
      return true;
    }
    if (const std::string allow = allowed_methods(request.path); !allow.empty()) {
      trace.route = "options";
      response.status = 204;
      response.set_header("Allow", allow + ", OPTIONS");
      return true;
    }
    // A file of the web page: what GET serves.
    if (!options.static_dir.empty() && resolve_static_file(options.static_dir, request.path)) {
      trace.route = "options";
      response.status = 204;
      response.set_header("Allow", "GET, HEAD, OPTIONS");
      return true;
    }
  }
  if (draining) {
    trace.route = "draining";
    send_error(response, ErrorCode::kUnavailable,
               "the server is shutting down; retry on another instance", request);
    return true;
  }
  return false;
}

// A whole request as httplib's process_request reads it, and the response it writes, buffered
// so that headers and body leave in one send (and a streamed body in pieces of kFlushAt).
class RequestStream : public httplib::Stream {
 public:
  RequestStream(const std::string& request, const Peer& peer, ResponseWriter& out)
      : request_(request), peer_(peer), out_(out) {}

  bool is_readable() const override { return true; }
  bool is_writable() const override { return !failed_; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, request_.size() - read_);
    std::memcpy(ptr, request_.data() + read_, n);
    read_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (failed_) return -1;
    // httplib writes the head in one piece, then a chunked body a chunk at a time: a streamed
    // answer (NDJSON frames of a video) reaches the client as each chunk is made.
    if (!head_written_) {
      head_written_ = true;
      streamed_ = std::string_view(ptr, size).find("Transfer-Encoding: chunked\r\n") !=
                  std::string_view::npos;
    }
    pending_.append(ptr, size);
    if ((streamed_ || pending_.size() >= kFlushAt) && !flush()) return -1;
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = peer_.remote_addr;
    port = peer_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = peer_.local_addr;
    port = peer_.local_port;
  }
  // No descriptor: every byte goes through read() and write() (and httplib's check that a
  // descriptor fits select() must pass).
  socket_t socket() const override { return INVALID_SOCKET; }

  bool flush() {
    if (!failed_ && !pending_.empty()) failed_ = !out_.write(pending_);
    pending_.clear();
    return !failed_;
  }

 private:
  static constexpr std::size_t kFlushAt = 64u << 10;
  const std::string& request_;
  std::size_t read_ = 0;
  const Peer& peer_;
  ResponseWriter& out_;
  std::string pending_;
  bool failed_ = false;
  bool head_written_ = false;
  bool streamed_ = false;
};

}  // namespace

// httplib's routing, handlers and response writing, fed by the connection loop: its protected
// process_request reads one request from a stream and writes the response to it.
class Router : public httplib::Server {
 public:
  using httplib::Server::process_request;
  // httplib ends streamed responses early once its own socket is unset; ours stands in for it.
  void set_serving(int socket) { svr_sock_ = socket; }
};

bool matches_route_pattern(std::string_view pattern, std::string_view path) {
  static constexpr std::string_view kAny = "([^/]+)";
  static constexpr std::string_view kDigits = "(\\d+)";
  while (!pattern.empty() || !path.empty()) {
    if (pattern.empty() || path.empty() || pattern.front() != '/' || path.front() != '/') {
      return false;
    }
    pattern.remove_prefix(1);
    path.remove_prefix(1);
    const std::string_view have = path.substr(0, path.find('/'));
    path.remove_prefix(have.size());
    if (pattern.rfind(kAny, 0) == 0) {
      pattern.remove_prefix(kAny.size());
      if (have.empty()) return false;
    } else if (pattern.rfind(kDigits, 0) == 0) {
      pattern.remove_prefix(kDigits.size());
      if (have.empty() ||
          !std::all_of(have.begin(), have.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return false;
      }
    } else {
      const std::string_view want = pattern.substr(0, pattern.find('/'));
      pattern.remove_prefix(want.size());
      if (want != have) return false;
    }
  }
  return true;
}

std::vector<RouteInfo> registered_routes() {
  std::vector<RouteInfo> out;
  for (const Route& route : kRoutes) {
    out.push_back({route.method, route.pattern, route.access == Access::kWrite,
                   route.access == Access::kPublic, route.query != kUncheckedQuery,
                   route.query != kUncheckedQuery ? route.query : "", route.conditional});
  }
  return out;
}

HttpServer::HttpServer(Services services, ServerOptions options)
    : services_(services), options_(std::move(options)), router_(std::make_unique<Router>()) {
  register_routes();
  ConnectionLimits limits;
  limits.max_connections = options_.max_connections;
  limits.idle_timeout = options_.keep_alive;
  limits.header_timeout = options_.request_timeout;
  limits.body_grace = options_.request_timeout;
  limits.max_body = options_.max_body_bytes;
  // Room for every inference worker and queued image to hold a full body, and a few more.
  limits.body_budget =
      std::max<std::size_t>(256u << 20, options_.max_body_bytes * (options_.threads + 8));
  RequestHandlers handlers;
  handlers.check_head = [this](const RequestHead& head) { return check_head(head); };
  handlers.serve = [this](const RequestHead& head, std::string request, const Peer& peer, bool last,
                          ResponseWriter& out) {
    ++answering_;
    struct Answered {
      std::atomic<int>& count;
      ~Answered() { --count; }
    } answered{answering_};
    const bool close = last || draining_;
    const std::string content_type =
        normalized_content_type(head.header("Content-Type").value_or(""));
    if (content_type.rfind("multipart/form-data", 0) == 0) {
      const std::size_t body = request.find("\r\n\r\n") + 4;
      if (auto refusal = check_multipart(content_type, std::string_view(request).substr(body))) {
        return out.write(render_refusal(*refusal, &head, close)) && !close;
      }
    }
    RequestStream stream(request, peer, out);
    bool closed = false;
    const AnsweringOn answering_on(out);
    router_->process_request(stream, close, closed, nullptr);
    return stream.flush() && !close && !closed && !draining_;
  };
  handlers.render = [this](const Refusal& refusal, const RequestHead* head) {
    return render_refusal(refusal, head, true);
  };
  // httplib holds a thread for each request in progress, and a recognition holds its thread
  // while it waits for an inference worker: more threads than workers plus queue, so that every
  // recognition that could be queued reaches the queue (and is answered 503 past it) while cheap
  // requests still find a thread. Idle and slow connections hold none.
  const std::size_t threads = options_.threads + options_.queue + 16;
  loop_ = std::make_unique<ConnectionLoop>(limits, threads, std::move(handlers));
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

std::optional<Refusal> HttpServer::check_head(const RequestHead& head) const {
  const std::string path = httplib::detail::decode_url(head.path, false);
  const Route* route = route_for(head.method, path);
  if (!route) {
    // Answered from the head, before a body that nothing would read is taken in (up to
    // --max-body-mb, with no key): a path served with other methods is 405, and any other
    // path 404, except for GET and HEAD (the page's files) and OPTIONS (a CORS preflight).
    if (head.method == "OPTIONS") return std::nullopt;
    if (const std::string allow = allowed_methods(path); !allow.empty()) {
      return Refusal{405, ErrorCode::kMethodNotAllowed,
                     head.method + " is not a method of " + path + ": it takes " + allow, 0};
    }
    if (head.method == "GET" || head.method == "HEAD") return std::nullopt;
    return Refusal{404, ErrorCode::kNotFound, "no route " + head.method + " " + path, 0};
  }
  try {
    authorize(route->access, options_, path, head.header("Authorization").value_or(""));
  } catch (const Error& e) {
    return Refusal{401, ErrorCode::kUnauthorized, e.what(), 0};
  }
  return std::nullopt;
}

std::string HttpServer::render_refusal(const Refusal& refusal, const RequestHead* head,
                                       bool close) {
  const std::string path = head ? httplib::detail::decode_url(head->path, false) : "";
  const std::string body = refusal.oip_path || is_oip_path(path)
                               ? oip_error_body(refusal.message)
                               : error_body(refusal.code, refusal.message, refusal.status);
  const std::string client_id = head ? head->header("X-Request-Id").value_or("") : "";
  const std::string id = is_sane_request_id(client_id) ? client_id : new_request_id();
  std::string out =
      "HTTP/1.1 " + std::to_string(refusal.status) + " " + reason_phrase(refusal.status) +
      "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\nAccept-Ranges: none\r\nX-Request-Id: " + id + "\r\n";
  if (close) out += "Connection: close\r\n";
  if (refusal.status == 401) out += "WWW-Authenticate: " + challenge(path) + "\r\n";
  if (refusal.status == 405) out += "Allow: " + allowed_methods(path) + ", OPTIONS\r\n";
  if (refusal.status == 503) {
    out += "Retry-After: " + std::to_string(std::max(1, refusal.retry_after_seconds)) + "\r\n";
  }
  const std::string origin = head ? head->header("Origin").value_or("") : "";
  if (!options_.cors_origins.empty()) out += "Vary: Origin\r\n";  // as answered_before_routing
  if (origin_allowed(options_.cors_origins, origin)) {
    out += "Access-Control-Allow-Origin: " + origin +
           "\r\nAccess-Control-Expose-Headers: " + kExposedHeaders + "\r\n";
  }
  const std::string method = head ? head->method : refusal.head_method ? "HEAD" : "-";
  // A HEAD answer has the headers a GET would have and no content (RFC 9110 9.3.2).
  out += "\r\n" + (method == "HEAD" ? std::string() : body);
  metrics_.record_request(method, "unrouted", refusal.status, 0.0);
  log_event(refusal.status >= 500 ? LogLevel::kError : LogLevel::kInfo, "request",
            {{"id", id},
             {"method", method},
             {"path", path},
             {"status", std::to_string(refusal.status), true},
             {"ms", "0.0", true},
             {"error", bounded_message(refusal.message)}});
  return out;
}

void HttpServer::register_routes() {
  context_.reset(new Context{services_, options_, [this] { return readiness(); }, metrics_,
                             [this] { return gauges(); }});
  for (const Route& route : kRoutes) register_route(route);
  register_error_responses();
  register_request_hooks();
  // The connection loop bounds bodies before they reach httplib; this is a second fence.
  router_->set_payload_max_length(options_.max_body_bytes);
  // What httplib's Keep-Alive header tells clients: the loop's limits.
  router_->set_keep_alive_timeout(options_.keep_alive.count());
  router_->set_keep_alive_max_count(10000);
  register_static_files();
}

void HttpServer::register_route(const Route& route) {
  httplib::Server::Handler handler = [this, route](const httplib::Request& request,
                                                   httplib::Response& response) {
    trace.route = route.pattern;
    metrics_.request_started();
    struct Finished {
      Metrics& metrics;
      ~Finished() { metrics.request_finished(); }
    } finished{metrics_};
    // The connection loop checked the key before reading the body; checked again here, where
    // the route is the one httplib chose.
    authorize(route.access, options_, request.path, request.get_header_value("Authorization"));
    refuse_unknown_query(route, request);
    refuse_unheld_if_match(route, request);
    refuse_unread_form(route, request);
    const DeclaredQuery declared(route.query);
    route.handler(*context_, request, response);
  };
  const std::string method = route.method;
  if (method == "GET") router_->Get(route.pattern, handler);
  if (method == "POST") router_->Post(route.pattern, handler);
  if (method == "PUT") router_->Put(route.pattern, handler);
  if (method == "DELETE") router_->Delete(route.pattern, handler);
}

void HttpServer::register_error_responses() {
  router_->set_exception_handler(send_exception);
  // Only fills in statuses that httplib set without a body; never rewrites one already written.
  const httplib::Server::HandlerWithResponse fill_in_error = [this](const httplib::Request& request,
                                                                    httplib::Response& response) {
    if (!response.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const int status = response.status;
    send_error(response, code_for_status(status), library_error_message(status, request, options_),
               request, 0, status);
    return httplib::Server::HandlerResponse::Handled;
  };
  router_->set_error_handler(fill_in_error);
}

void HttpServer::register_request_hooks() {
  router_->set_pre_routing_handler(
      [this](const httplib::Request& request, httplib::Response& response) {
        // httplib tells a HEAD "Accept-Ranges: bytes" unless the header is set already, but
        // Range is dropped from every request (request_head.cpp): no ranges are served. Said on
        // every answer, since a HEAD's headers are its GET's (RFC 9110 9.3.2).
        response.set_header("Accept-Ranges", "none");
        return answered_before_routing(request, response, options_, draining_)
                   ? httplib::Server::HandlerResponse::Handled
                   : httplib::Server::HandlerResponse::Unhandled;
      });
  // Runs once the status and body are final and before they are sent, so a client that has its
  // answer also sees it counted.
  router_->set_post_routing_handler([this](const httplib::Request& request,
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
  router_->set_logger(log_request);
}

// Our own file handler, not set_mount_point (whose stat() follows symlinks out of the folder):
// every path is realpath()ed and must stay under the folder. Registered last, so every route
// above wins; what it cannot serve is the usual 404.
void HttpServer::register_static_files() {
  router_->Get("/(.*)", [this](const httplib::Request& request, httplib::Response& response) {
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
  const int bound = loop_->bind(host, port);
  router_->set_serving(loop_->listening_socket());
  return bound;
}

void HttpServer::listen() { loop_->run(); }

void HttpServer::stop() {
  router_->set_serving(INVALID_SOCKET);
  loop_->stop();
}

void HttpServer::drain(std::chrono::milliseconds timeout) {
  draining_ = true;
  loop_->close_idle();
  const auto wait = [this](std::chrono::steady_clock::duration most) {
    const auto deadline = std::chrono::steady_clock::now() + most;
    while (answering_ > 0 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  // Near the deadline, long work (a video) is told to stop at its next frame, rather than
  // hold the process, and its port, for as long as it would have run.
  const auto grace = std::min<std::chrono::steady_clock::duration>(kAbandonGrace, timeout / 4);
  wait(timeout - grace);
  if (answering_ > 0) {
    loop_->abandon_busy();
    wait(grace);
  }
  stop();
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

bool HttpServer::is_running() const { return loop_->running(); }

}  // namespace grasp::api
