#pragma once

#include <string>

#include "error.h"

namespace grasp::api {

// The one mapping from error codes to HTTP statuses.
int http_status(ErrorCode code);

// The one JSON error shape: {"error": {"code": "...", "message": "...", "status": N}}.
std::string error_body(ErrorCode code, const std::string& message);
// The same shape for a status the code does not map to by itself (414 and 431 are too_large).
std::string error_body(ErrorCode code, const std::string& message, int status);

// The Open Inference Protocol's paths (/v2 and everything under /v2/) answer errors in that
// protocol's shape instead: {"error": "message"}.
bool is_oip_path(const std::string& path);
std::string oip_error_body(const std::string& message);

// An error message as the server sends and logs it: at most kMaxMessageBytes, cut at a UTF-8
// character with "... (N bytes)" after it. Messages may quote what the client sent, which can be
// megabytes; the answer and the log line stay small whatever it was.
constexpr std::size_t kMaxMessageBytes = 1024;
std::string bounded_message(const std::string& message);

// The code for a status that the HTTP library produced by itself (404 route, 413 body, ...).
ErrorCode code_for_status(int status);

}  // namespace grasp::api
