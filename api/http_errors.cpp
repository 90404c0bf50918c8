#include "http_errors.h"

#include <nlohmann/json.hpp>

namespace grasp::api {

int http_status(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput:
      return 400;
    case ErrorCode::kUnauthorized:
      return 401;
    case ErrorCode::kNotFound:
      return 404;
    case ErrorCode::kMethodNotAllowed:
      return 405;
    case ErrorCode::kConflict:
      return 409;
    case ErrorCode::kPreconditionFailed:
      return 412;
    case ErrorCode::kTooLarge:
      return 413;
    case ErrorCode::kUnsupportedMedia:
      return 415;
    case ErrorCode::kTimeout:
      return 408;
    case ErrorCode::kUnavailable:
      return 503;
    case ErrorCode::kInternal:
      return 500;
  }
  return 500;
}

ErrorCode code_for_status(int status) {
  switch (status) {
    case 400:
      return ErrorCode::kInvalidInput;
    case 401:
      return ErrorCode::kUnauthorized;
    case 404:
      return ErrorCode::kNotFound;
    case 405:
      return ErrorCode::kMethodNotAllowed;
    case 408:
      return ErrorCode::kTimeout;
    case 409:
      return ErrorCode::kConflict;
    case 412:
      return ErrorCode::kPreconditionFailed;
    case 413:
    case 414:
    case 431:
      return ErrorCode::kTooLarge;
    case 415:
      return ErrorCode::kUnsupportedMedia;
    case 503:
      return ErrorCode::kUnavailable;
    default:
      return status >= 500 ? ErrorCode::kInternal : ErrorCode::kInvalidInput;
  }
}

std::string error_body(ErrorCode code, const std::string& message) {
  return error_body(code, message, http_status(code));
}

std::string bounded_message(const std::string& message) {
  if (message.size() <= kMaxMessageBytes) return message;
  std::size_t cut = kMaxMessageBytes - 64;  // room for the note
  while (cut > 0 && (static_cast<unsigned char>(message[cut]) & 0xC0) == 0x80) --cut;
  return message.substr(0, cut) + "... (" + std::to_string(message.size()) + " bytes)";
}

std::string error_body(ErrorCode code, const std::string& message, int status) {
  nlohmann::ordered_json body;
  body["error"] = {
      {"code", error_code_name(code)}, {"message", bounded_message(message)}, {"status", status}};
  // Messages may quote client input; replace invalid UTF-8 rather than fail to report.
  return body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

bool is_oip_path(const std::string& path) { return path == "/v2" || path.rfind("/v2/", 0) == 0; }

std::string oip_error_body(const std::string& message) {
  const nlohmann::json body = {{"error", bounded_message(message)}};
  return body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace grasp::api
