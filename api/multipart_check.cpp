#include "multipart_check.h"

#include <algorithm>
#include <cctype>
#include <string>

namespace grasp::api {
namespace {

Refusal malformed(const std::string& problem) {
  return Refusal{400, ErrorCode::kInvalidInput,
                 "the multipart/form-data body is malformed: " + problem, 0};
}

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// "Content-Disposition: form-data; name=..." in any case.
bool names_the_part(std::string_view line) {
  const std::string text = lower(line);
  return text.rfind("content-disposition:", 0) == 0 &&
         text.find("form-data") != std::string::npos && text.find("name=\"") != std::string::npos;
}

}  // namespace

std::optional<std::string_view> multipart_boundary(std::string_view content_type) {
  // As the HTTP library reads it: everything after "boundary=", less enclosing quotes.
  const std::size_t at = content_type.find("boundary=");
  if (at == std::string_view::npos) return std::nullopt;
  std::string_view boundary = content_type.substr(at + 9);
  if (boundary.size() >= 2 && boundary.front() == '"' && boundary.back() == '"') {
    boundary = boundary.substr(1, boundary.size() - 2);
  }
  if (boundary.empty()) return std::nullopt;
  return boundary;
}

std::optional<Refusal> check_multipart(std::string_view content_type, std::string_view body) {
  const auto boundary = multipart_boundary(content_type);
  if (!boundary) return malformed("the Content-Type has no boundary parameter");
  const std::string b(*boundary);
  const std::string opening = "--" + b + "\r\n";
  std::size_t at = body.find(opening);
  if (at == std::string_view::npos) {
    return malformed("no line '--" + b + "' opens the first part");
  }
  at += opening.size();
  const std::string delimiter = "\r\n--" + b;
  for (std::size_t part = 1;; ++part) {
    if (part > kMaxMultipartParts) {
      return Refusal{413, ErrorCode::kTooLarge,
                     "the form has more than " + std::to_string(kMaxMultipartParts) +
                         " parts; at most " + std::to_string(kMaxMultipartParts) + " are read",
                     0};
    }
    const std::string which = "part " + std::to_string(part);
    bool named = false;
    while (true) {
      const std::size_t end = body.find("\r\n", at);
      if (end == std::string_view::npos) return malformed(which + "'s headers do not end");
      const std::string_view line = body.substr(at, end - at);
      if (line.size() > kMaxPartHeaderLine) {
        return malformed(which + " has a header line over " + std::to_string(kMaxPartHeaderLine) +
                         " bytes");
      }
      at = end + 2;
      if (line.empty()) break;
      named = named || names_the_part(line);
    }
    if (!named) {
      return malformed(which + " has no 'Content-Disposition: form-data; name=\"...\"' header");
    }
    const std::size_t end = body.find(delimiter, at);
    if (end == std::string_view::npos) {
      return malformed(which + " is not followed by a line '--" + b + "'");
    }
    at = end + delimiter.size();
    const std::string_view rest = body.substr(at);
    if (rest.rfind("\r\n", 0) == 0) {
      at += 2;
      continue;
    }
    if (rest.rfind("--\r\n", 0) == 0) return std::nullopt;
    return malformed("the body does not end with a line '--" + b + "--' (and CRLF)");
  }
}

}  // namespace grasp::api
