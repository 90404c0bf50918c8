// What the connection loop does with a client's bytes before any handler: find and parse the
// head, and read a chunked body from what follows, fed in pieces the input's first byte sizes.
// Properties: an accepted head's normalized form parses to the same framing with one length;
// the decoder never consumes past its input nor yields more body than its limit; the multipart
// check on the rest never crashes. Anything escaping, or a sanitizer report, is a finding.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "chunked_body.h"
#include "multipart_check.h"
#include "request_head.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t step = 1 + data[0] % 64;
  const std::string_view input(reinterpret_cast<const char*>(data) + 1, size - 1);
  const auto end = grasp::api::find_head_end(input);
  if (!end || *end > input.size()) return 0;
  grasp::api::HeadLimits limits;
  auto parsed = grasp::api::parse_request_head(input.substr(0, *end), limits);
  const std::string_view rest = input.substr(*end);
  if (auto* head = std::get_if<grasp::api::RequestHead>(&parsed)) {
    const std::string normalized = grasp::api::normalized_head(*head, rest.size());
    grasp::api::HeadLimits roomier = limits;  // the normalized head may gain a Content-Length
    roomier.max_headers += 1;
    roomier.max_head += 64;
    auto again = grasp::api::parse_request_head(normalized, roomier);
    const auto* same = std::get_if<grasp::api::RequestHead>(&again);
    if (!same || same->method != head->method || same->target != head->target) __builtin_trap();
    if (same->framing == grasp::api::BodyFraming::kChunked) __builtin_trap();
    if (same->framing == grasp::api::BodyFraming::kLength && same->content_length != rest.size())
      __builtin_trap();
    grasp::api::check_multipart(head->header("Content-Type").value_or(""), rest);
  }
  constexpr std::size_t kMax = 4096;
  grasp::api::ChunkedBody body(kMax);
  std::string decoded;
  std::size_t at = 0;
  while (at < rest.size() && body.state() == grasp::api::ChunkedBody::State::kMore) {
    const std::string_view piece = rest.substr(at, step);
    const std::size_t used = body.feed(piece, decoded);
    if (used > piece.size()) __builtin_trap();
    at += used;
    if (used < piece.size() && body.state() == grasp::api::ChunkedBody::State::kMore) {
      __builtin_trap();  // it stops early only once it is done or has failed
    }
  }
  if (decoded.size() > kMax) __builtin_trap();
  return 0;
}
