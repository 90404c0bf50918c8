#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

#include "request_head.h"

namespace grasp::api {

// More parts than any form of ours needs (16 images plus a few fields).
constexpr std::size_t kMaxMultipartParts = 64;
// A part's header line: far over any real file name, far under what std::regex (which the HTTP
// library runs on Content-Disposition) can recurse through.
constexpr std::size_t kMaxPartHeaderLine = 2048;

// Checks a multipart/form-data body before the HTTP library parses it, so that what it would
// refuse is refused with the reason: no boundary parameter, no opening or closing delimiter,
// a part without a Content-Disposition name, a part header line over kMaxPartHeaderLine (400),
// or more than kMaxMultipartParts parts (413). nullopt when the body is well formed.
std::optional<Refusal> check_multipart(std::string_view content_type, std::string_view body);

// The boundary parameter of a multipart Content-Type (quotes removed); nullopt without one.
std::optional<std::string_view> multipart_boundary(std::string_view content_type);

}  // namespace grasp::api
