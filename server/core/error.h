#pragma once

#include <stdexcept>
#include <string>

namespace grasp {

// The project's one error type. Adapters translate library failures (SQLite codes, cv::Exception,
// JSON parse errors) into it; the HTTP layer maps the code to a status in one place.
enum class ErrorCode {
  kInvalidInput,        // 400: the request is malformed or names something invalid
  kUnauthorized,        // 401: a key is required and missing or wrong
  kNotFound,            // 404
  kMethodNotAllowed,    // 405: the path is served, not with this method
  kConflict,            // 409: the write collides with existing state (a name already taken)
  kPreconditionFailed,  // 412: If-Match named a stale revision
  kTooLarge,            // 413: body, image or pixel count over a configured limit
  kUnsupportedMedia,    // 415: a content type or image format we do not read
  kTimeout,             // 408: the request did not arrive in time
  kUnavailable,         // 503: not ready yet, or overloaded
  kInternal,            // 500
};

// A message may quote client input, NUL bytes included; what() is a C string and would end at the
// first of them, so each is written "\0".
std::string without_nul(const std::string& message);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message)
      : std::runtime_error(without_nul(message)), code_(code) {}
  // An unavailable error that knows when trying again is worthwhile (Retry-After).
  Error(ErrorCode code, const std::string& message, int retry_after_seconds)
      : std::runtime_error(without_nul(message)),
        code_(code),
        retry_after_seconds_(retry_after_seconds) {}
  ErrorCode code() const { return code_; }
  // 0 when the error has no opinion.
  int retry_after_seconds() const { return retry_after_seconds_; }

 private:
  ErrorCode code_;
  int retry_after_seconds_ = 0;
};

// A stable snake_case name for the code, as clients see it in the JSON error body.
const char* error_code_name(ErrorCode code);

}  // namespace grasp
