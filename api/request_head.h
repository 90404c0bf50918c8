#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "error.h"

namespace grasp::api {

// What the connection layer accepts of a request's head before a handler sees it.
struct HeadLimits {
  // The request line without its CRLF, longer: 414. The HTTP library the handlers use reads no
  // longer one (8192 with the CRLF, its CPPHTTPLIB_REQUEST_URI_MAX_LENGTH) and would answer its
  // own 414 for the two lengths between.
  std::size_t max_request_line = 8190;
  std::size_t max_head = 32768;   // request line and headers; longer: 431
  std::size_t max_headers = 100;  // more: 431
  // One header line without its CRLF, longer: 431. The HTTP library the handlers use reads no
  // longer line (8192 with the CRLF, its CPPHTTPLIB_HEADER_MAX_LENGTH) and would answer one as a
  // body it could not read.
  std::size_t max_header_line = 8190;
};

// How the body after a head is delimited (RFC 9112 section 6).
enum class BodyFraming { kNone, kLength, kChunked };

// A request line and its headers, validated. The body framing is unambiguous by construction:
// a head that could be read two ways (two lengths, a length and a transfer coding, a coding other
// than chunked) never becomes a RequestHead.
struct RequestHead {
  std::string method;
  std::string target;     // as sent (origin form; an absolute-form target is reduced to it)
  std::string path;       // the target up to '?', still percent-encoded
  int minor_version = 1;  // HTTP/1.x
  std::vector<std::pair<std::string, std::string>> headers;  // in order; values trimmed
  BodyFraming framing = BodyFraming::kNone;
  std::uint64_t content_length = 0;  // with kLength
  bool expect_continue = false;      // "Expect: 100-continue"
  bool keep_alive = true;            // the client lets the connection carry another request

  // The first value of the header named `name` (case-insensitive); nullopt when absent.
  std::optional<std::string> header(std::string_view name) const;
};

// An answer the connection layer gives by itself, before any handler: status, code and why.
struct Refusal {
  int status = 400;
  ErrorCode code = ErrorCode::kInvalidInput;
  std::string message;
  int retry_after_seconds = 0;  // with 503
  // The request line names a path under /v2 though the head around it was refused: the answer
  // takes the Open Inference Protocol's error shape, as every answer under /v2 does.
  bool oip_path = false;
  // The request line, parsed or not, is a HEAD's: the answer carries headers and no content.
  bool head_method = false;
};

// Whether the request line at the start of `pending` (parsed or not) names a path under /v2.
bool names_oip_path(std::string_view pending);

// The length of the head at the start of `buffer` (through its blank line), or nullopt while
// the blank line has not arrived.
std::optional<std::size_t> find_head_end(std::string_view buffer);

// Parses a complete head (as find_head_end delimits it). A Refusal for anything malformed or
// ambiguous: lines not ended by CRLF, a bad request line or version, obsolete line folding,
// whitespace before a header's colon, control characters in a value, a missing or repeated Host
// (HTTP/1.1), Content-Length that is not one decimal number (or several that disagree),
// Transfer-Encoding other than exactly "chunked" or together with Content-Length, an Expect other
// than 100-continue; 414 and 431 past `limits`.
std::variant<RequestHead, Refusal> parse_request_head(std::string_view head,
                                                      const HeadLimits& limits);

// The head as the handlers' HTTP library reads it: the request line and headers as sent, less
// Transfer-Encoding, Expect, Range and If-Range, with one Content-Length of `body_length` where a
// body may be and the Content-Type normalized_content_type() makes of it.
std::string normalized_head(const RequestHead& head, std::size_t body_length);

// A Content-Type as the handlers' library reads it: a multipart/form-data one becomes
// "multipart/form-data; boundary=B", its other parameters dropped (the library takes everything
// after "boundary=" as the boundary, so "boundary=B; charset=utf-8" would not parse); any other
// has its media type (not its parameters) put in lower case, as media types compare, but
// application/x-www-form-urlencoded (curl -d's default), spelt
// "Application/x-www-form-urlencoded": the library would parse such a body as a form, and answer
// 413 past 8 KiB, though no route reads a form from one (a JSON body sent by curl -d is read).
std::string normalized_content_type(std::string_view content_type);

// Case-insensitive ASCII comparison, as header names compare.
bool same_token(std::string_view a, std::string_view b);

}  // namespace grasp::api
