#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "http_server.h"
#include "label_studio_service.h"

namespace grasp::api {

// An http(s) URL as a request needs it. nullopt for another scheme, userinfo ("user@host"),
// a bad port or an empty host.
struct HttpUrl {
  bool https = false;
  std::string host;  // lowercased
  int port = 0;
  std::string target = "/";    // path and query, without the fragment
  std::string origin() const;  // "http://host:port"
};
std::optional<HttpUrl> parse_http_url(std::string_view text);

// The absolute URL a task's image URL stands for, as label-studio-sdk resolves it: s3://, gs://
// and azure-blob:// through Label Studio's /tasks/{id}/presign/?fileuri=<URL-safe base64>,
// upload/... under /data/, other paths joined to `label_studio_url`. std::runtime_error saying
// what is missing (--label-studio-url, a task id) or that the URL is of no kind we fetch.
std::string resolve_task_url(const std::string& url, const std::string& label_studio_url,
                             std::optional<std::int64_t> task_id);

// Whether the URL's host and port are one of the "HOST[:PORT]" entries; an entry without a port
// allows only the scheme's default one.
bool host_allowed(const HttpUrl& url, const std::vector<std::string>& hosts);

// The exp claim of a well-formed JWT (three base64url parts, header and payload JSON objects);
// nullopt for anything else.
std::optional<long long> jwt_expiry(const std::string& token);

// Task images over HTTP, from Label Studio's origin (with its token) and the
// --label-studio-image-host hosts only. Redirects are followed only to those; a body is read
// only up to `max_bytes` (refused from its Content-Length when that says more); connect, read
// and whole-download deadlines apply. A personal access token (a JWT whose exp is ahead, as
// label-studio-sdk decides) is exchanged at /api/token/refresh/ and the access token sent as
// "Bearer"; any other token goes as "Token". Failures' reasons go to `why` (else the log); they are
// thrown as unavailable "could not fetch the task's image". data: URLs are decoded in place.
class HttpImageFetcher : public ImageFetcher {
 public:
  HttpImageFetcher(LabelStudioOptions options, std::size_t max_bytes);
  std::string fetch(const std::string& url, std::optional<std::int64_t> task_id,
                    std::string* why) override;

 private:
  std::string download(const std::string& absolute);
  std::string authorization();

  LabelStudioOptions options_;
  std::optional<HttpUrl> label_studio_;
  std::size_t max_bytes_;
  std::mutex token_mutex_;  // guards the exchanged access token
  std::string access_token_;
  long long access_expires_ = 0;
};

}  // namespace grasp::api
