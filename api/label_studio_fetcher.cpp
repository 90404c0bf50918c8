#include "label_studio_fetcher.h"

#include <httplib.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "base64.h"
#include "error.h"
#include "log.h"

namespace grasp::api {
namespace {

constexpr int kMaxRedirects = 5;
constexpr int kConnectSeconds = 5;
constexpr int kReadSeconds = 20;
constexpr int kDownloadSeconds = 60;           // a whole image, however slowly it trickles
constexpr std::size_t kTokenBytes = 64 << 10;  // a token exchange's answer

// Why a fetch was not made or not finished: for the log, never for the caller. `permanent` when
// asking again cannot help (an address or a size this server will not fetch), so the caller is
// told its request is at fault rather than to retry.
struct Refused : std::runtime_error {
  explicit Refused(const std::string& why, bool for_good = false)
      : std::runtime_error(why), permanent(for_good) {}
  bool permanent;
};

bool starts_with(std::string_view text, std::string_view prefix) {
  if (text.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(text[i])) != prefix[i]) return false;
  }
  return true;
}

std::string lower(std::string text) {
  for (auto& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::string without_trailing_slash(std::string text) {
  while (!text.empty() && text.back() == '/') text.pop_back();
  return text;
}

long long unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The URL without its query, which for presigned storage holds credentials.
std::string loggable(const std::string& url) {
  if (starts_with(url, "data:")) return "data:...";
  return url.substr(0, std::min(url.find('?'), std::size_t{200}));
}

bool is_redirect(int status) {
  return status == 301 || status == 302 || status == 303 || status == 307 || status == 308;
}

// Where a Location header leads from `from`.
std::string follow(const HttpUrl& from, const std::string& location) {
  if (starts_with(location, "http://") || starts_with(location, "https://")) return location;
  if (location.rfind("//", 0) == 0) return (from.https ? "https:" : "http:") + location;
  if (location.rfind('/', 0) == 0) return from.origin() + location;
  const std::string path = from.target.substr(0, from.target.find('?'));
  return from.origin() + path.substr(0, path.rfind('/') + 1) + location;
}

std::unique_ptr<httplib::ClientImpl> client_for(const HttpUrl& url) {
  std::unique_ptr<httplib::ClientImpl> client;
  if (url.https) {
#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
    client = std::make_unique<httplib::SSLClient>(url.host, url.port);
#else
    throw Refused("https needs cpp-httplib built with OpenSSL", true);
#endif
  } else {
    client = std::make_unique<httplib::ClientImpl>(url.host, url.port);
  }
  client->set_connection_timeout(kConnectSeconds);
  client->set_read_timeout(kReadSeconds);
  client->set_write_timeout(kConnectSeconds);
  client->set_follow_location(false);  // each hop is checked against the allowed hosts here
  return client;
}

}  // namespace

std::string HttpUrl::origin() const {
  return std::string(https ? "https://" : "http://") + host + ":" + std::to_string(port);
}

std::optional<HttpUrl> parse_http_url(std::string_view text) {
  HttpUrl url;
  if (starts_with(text, "https://")) {
    url.https = true;
    text.remove_prefix(8);
  } else if (starts_with(text, "http://")) {
    text.remove_prefix(7);
  } else {
    return std::nullopt;
  }
  const std::size_t end = std::min(text.find_first_of("/?#"), text.size());
  const std::string_view authority = text.substr(0, end);
  std::string_view rest = text.substr(end);
  rest = rest.substr(0, std::min(rest.find('#'), rest.size()));
  if (authority.find('@') != std::string_view::npos) return std::nullopt;
  std::string_view host = authority;
  std::string_view port;
  if (const auto colon = authority.rfind(':'); colon != std::string_view::npos) {
    host = authority.substr(0, colon);
    port = authority.substr(colon + 1);
  }
  if (host.empty() || host.size() > 253) return std::nullopt;
  for (char c : host) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-') return std::nullopt;
  }
  url.host = lower(std::string(host));
  url.port = url.https ? 443 : 80;
  if (!port.empty()) {
    if (port.size() > 5) return std::nullopt;
    int value = 0;
    for (char c : port) {
      if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
      value = value * 10 + (c - '0');
    }
    if (value < 1 || value > 65535) return std::nullopt;
    url.port = value;
  }
  url.target = rest.empty() ? "/" : std::string(rest);
  if (url.target[0] == '?') url.target = "/" + url.target;
  return url;
}

std::string resolve_task_url(const std::string& url, const std::string& label_studio_url,
                             std::optional<std::int64_t> task_id) {
  const std::string base = without_trailing_slash(label_studio_url);
  const auto need_label_studio = [&] {
    if (base.empty()) {
      throw Refused("'" + loggable(url) + "' is on Label Studio: start the server with " +
                        "--label-studio-url",
                    true);
    }
  };
  if (starts_with(url, "s3:") || starts_with(url, "gs:") || starts_with(url, "azure-blob:")) {
    need_label_studio();
    if (!task_id) throw Refused("a cloud storage URI needs the task's id to be presigned", true);
    // label-studio io_storages/proxy_api.py decodes fileuri as URL-safe base64.
    std::string encoded;
    for (char c : encode_base64url(url))
      encoded += c == '=' ? std::string("%3D") : std::string(1, c);
    return base + "/tasks/" + std::to_string(*task_id) + "/presign/?fileuri=" + encoded;
  }
  if (url.rfind("upload/", 0) == 0 || url.rfind("/upload/", 0) == 0) {
    need_label_studio();
    return base + "/data" + (url[0] == '/' ? "" : "/") + url;
  }
  if (!url.empty() && url[0] == '/') {
    need_label_studio();
    return base + url;
  }
  if (starts_with(url, "http://") || starts_with(url, "https://")) return url;
  throw Refused(
      "'" + loggable(url) + "' is not http(s), data:, a cloud storage URI or a Label Studio path",
      true);
}

bool host_allowed(const HttpUrl& url, const std::vector<std::string>& hosts) {
  for (const auto& entry : hosts) {
    const auto colon = entry.rfind(':');
    const std::string host = lower(entry.substr(0, colon));
    const int port =
        colon == std::string::npos ? (url.https ? 443 : 80) : std::atoi(entry.c_str() + colon + 1);
    if (host == url.host && port == url.port) return true;
  }
  return false;
}

std::optional<long long> jwt_expiry(const std::string& token) {
  const auto first = token.find('.');
  const auto second = first == std::string::npos ? first : token.find('.', first + 1);
  if (second == std::string::npos || token.find('.', second + 1) != std::string::npos) {
    return std::nullopt;
  }
  for (char c : token) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') {
      return std::nullopt;
    }
  }
  try {
    const auto header = nlohmann::json::parse(decode_base64(token.substr(0, first)));
    const auto payload =
        nlohmann::json::parse(decode_base64(token.substr(first + 1, second - first - 1)));
    if (!header.is_object() || !payload.is_object() || !payload.contains("exp") ||
        !payload["exp"].is_number()) {
      return std::nullopt;
    }
    return payload["exp"].get<long long>();
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

HttpImageFetcher::HttpImageFetcher(LabelStudioOptions options, std::size_t max_bytes)
    : options_(std::move(options)),
      label_studio_(parse_http_url(options_.url)),
      max_bytes_(max_bytes) {}

std::string HttpImageFetcher::fetch(const std::string& url, std::optional<std::int64_t> task_id,
                                    std::string* why) {
  // Inside the request body already, so bounded by --max-body-mb.
  if (starts_with(url, "data:")) return decode_base64(url);
  try {
    return download(resolve_task_url(url, options_.url, task_id));
  } catch (const Refused& refused) {
    if (why != nullptr) {
      *why = std::string(refused.what()) + " (" + loggable(url) + ")";
    } else {
      log_event(LogLevel::kWarning, "label studio image not fetched",
                {{"url", loggable(url)},
                 {"task", task_id ? std::to_string(*task_id) : ""},
                 {"reason", refused.what()}});
    }
    if (refused.permanent) {
      throw Error(ErrorCode::kInvalidInput,
                  "the task's image is not one this server may fetch (its address or host: see "
                  "--label-studio-url and --label-studio-image-host)");
    }
    throw Error(ErrorCode::kUnavailable, "could not fetch the task's image");
  }
}

std::string HttpImageFetcher::download(const std::string& absolute) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kDownloadSeconds);
  std::string current = absolute;
  for (int hop = 0; hop <= kMaxRedirects; ++hop) {
    const std::optional<HttpUrl> url = parse_http_url(current);
    if (!url) throw Refused("'" + loggable(current) + "' is not a plain http(s) URL", true);
    const bool to_label_studio = label_studio_ && url->origin() == label_studio_->origin();
    if (!to_label_studio && !host_allowed(*url, options_.image_hosts)) {
      throw Refused(
          url->origin() + " is neither --label-studio-url nor a --label-studio-image-host", true);
    }
    httplib::Headers headers;
    if (to_label_studio && !options_.token.empty()) {
      headers.emplace("Authorization", authorization());
    }
    int status = 0;
    std::string location;
    std::string body;
    const char* stopped = nullptr;
    auto client = client_for(*url);
    const auto result = client->Get(
        url->target, headers,
        [&](const httplib::Response& response) {
          status = response.status;
          if (is_redirect(status)) location = response.get_header_value("Location");
          if (status != 200) return false;  // its body is not wanted
          const std::string length = response.get_header_value("Content-Length");
          if (!length.empty() && std::strtoull(length.c_str(), nullptr, 10) > max_bytes_) {
            stopped = "its Content-Length is over --max-body-mb";
            return false;
          }
          return true;
        },
        [&](const char* data, std::size_t size) {
          if (body.size() + size > max_bytes_) {
            stopped = "its body is over --max-body-mb";
            return false;
          }
          if (std::chrono::steady_clock::now() > deadline) {
            stopped = "the download took too long";
            return false;
          }
          body.append(data, size);
          return true;
        });
    if (stopped) throw Refused(url->origin() + ": " + stopped);
    if (is_redirect(status)) {
      if (location.empty()) throw Refused(url->origin() + " redirected without a Location");
      current = follow(*url, location);
      continue;
    }
    if (status != 0 && status != 200) {
      throw Refused(url->origin() + " answered " + std::to_string(status));
    }
    if (!result) throw Refused(url->origin() + ": " + httplib::to_string(result.error()));
    return body;
  }
  throw Refused("more than " + std::to_string(kMaxRedirects) + " redirects");
}

std::string HttpImageFetcher::authorization() {
  const std::string& token = options_.token;
  const long long now = unix_now();
  const std::optional<long long> expiry = jwt_expiry(token);
  if (!expiry || *expiry <= now) return "Token " + token;
  std::lock_guard<std::mutex> lock(token_mutex_);
  if (!access_token_.empty() && access_expires_ > now + 10) return "Bearer " + access_token_;
  std::string answer;
  auto client = client_for(*label_studio_);
  const std::string path =
      label_studio_->target == "/" ? "" : without_trailing_slash(label_studio_->target);
  const auto result = client->Post((path + "/api/token/refresh/").c_str(),
                                   nlohmann::json{{"refresh", token}}.dump(), "application/json");
  if (!result) throw Refused("the token exchange failed: " + httplib::to_string(result.error()));
  if (result->status != 200) {
    throw Refused("the token exchange answered " + std::to_string(result->status));
  }
  if (result->body.size() > kTokenBytes) throw Refused("the token exchange's answer is too long");
  const auto body = nlohmann::json::parse(result->body, nullptr, false);
  if (!body.is_object() || !body.contains("access") || !body["access"].is_string()) {
    throw Refused("the token exchange's answer has no access token");
  }
  access_token_ = body["access"].get<std::string>();
  access_expires_ = jwt_expiry(access_token_).value_or(now + 60);
  return "Bearer " + access_token_;
}

}  // namespace grasp::api
