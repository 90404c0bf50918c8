#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace grasp::api {

// Decodes a chunked request body (RFC 9112 section 7.1) as its bytes arrive, strictly: sizes in
// hex without overflow, every line ended by CRLF, chunk extensions and trailers skipped within
// small bounds. Never reads past the body's end, so a pipelined request after it stays unread.
class ChunkedBody {
 public:
  enum class State { kMore, kDone, kMalformed, kTooLarge };

  explicit ChunkedBody(std::size_t max_body) : max_body_(max_body) {}

  // Consumes what it can of `input`, appending the body's data to `body`, and returns how many
  // bytes it consumed: all of `input` while kMore, fewer once the body ended (or failed).
  std::size_t feed(std::string_view input, std::string& body);

  State state() const { return state_; }
  // Why it is kMalformed.
  const std::string& problem() const { return problem_; }

 private:
  enum class Step { kSize, kExtension, kSizeEnd, kData, kDataCr, kDataLf, kTrailer, kTrailerEnd };

  void fail(std::string problem);

  std::size_t max_body_;
  State state_ = State::kMore;
  Step step_ = Step::kSize;
  std::string problem_;
  std::uint64_t chunk_ = 0;        // the chunk size being read, then the data left of it
  std::size_t size_digits_ = 0;    // hex digits of the size line so far
  std::size_t line_bytes_ = 0;     // bytes of the current size or trailer line
  std::size_t trailer_bytes_ = 0;  // all trailer bytes so far
  std::size_t received_ = 0;       // body bytes so far
  std::string line_;               // the size line's extensions, or the trailer line, so far
};

}  // namespace grasp::api
