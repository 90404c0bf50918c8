#include "chunked_body.h"

#include <algorithm>

namespace grasp::api {
namespace {

constexpr std::size_t kMaxSizeLine = 1024;  // the size, extensions and CRLF
constexpr std::size_t kMaxTrailers = 8192;
constexpr std::size_t kMaxSizeDigits = 15;  // 2^60: far over any body limit, far from overflow

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

void ChunkedBody::fail(std::string problem) {
  state_ = State::kMalformed;
  problem_ = "the chunked body is malformed: " + std::move(problem);
}

std::size_t ChunkedBody::feed(std::string_view input, std::string& body) {
  std::size_t at = 0;
  while (at < input.size() && state_ == State::kMore) {
    const char c = input[at];
    switch (step_) {
      case Step::kSize:
      case Step::kExtension:
        if (++line_bytes_ > kMaxSizeLine) {
          fail("a chunk-size line is over " + std::to_string(kMaxSizeLine) + " bytes");
          return at;
        }
        if (c == '\r') {
          if (size_digits_ == 0) {
            fail("a chunk has no size");
            return at;
          }
          step_ = Step::kSizeEnd;
        } else if (step_ == Step::kExtension) {
          if (c == '\n') {
            fail("a chunk-size line ends without CR");
            return at;
          }
        } else if (c == ';' || c == ' ' || c == '\t') {
          if (size_digits_ == 0) {
            fail("a chunk has no size");
            return at;
          }
          step_ = Step::kExtension;
        } else if (hex_value(c) >= 0) {
          if (++size_digits_ > kMaxSizeDigits) {
            fail("a chunk size has too many digits");
            return at;
          }
          chunk_ = chunk_ * 16 + static_cast<std::uint64_t>(hex_value(c));
        } else {
          fail("a chunk size is not hexadecimal");
          return at;
        }
        ++at;
        break;
      case Step::kSizeEnd:
        if (c != '\n') {
          fail("a chunk-size line's CR is not followed by LF");
          return at;
        }
        ++at;
        line_bytes_ = 0;
        size_digits_ = 0;
        if (chunk_ == 0) {
          step_ = Step::kTrailer;
        } else if (chunk_ > max_body_ - std::min<std::uint64_t>(received_, max_body_)) {
          state_ = State::kTooLarge;
          return at;
        } else {
          step_ = Step::kData;
        }
        break;
      case Step::kData: {
        const std::size_t take =
            static_cast<std::size_t>(std::min<std::uint64_t>(chunk_, input.size() - at));
        body.append(input.data() + at, take);
        at += take;
        received_ += take;
        chunk_ -= take;
        if (chunk_ == 0) step_ = Step::kDataCr;
        break;
      }
      case Step::kDataCr:
        if (c != '\r') {
          fail("a chunk's data is longer than its size");
          return at;
        }
        ++at;
        step_ = Step::kDataLf;
        break;
      case Step::kDataLf:
        if (c != '\n') {
          fail("a chunk's data does not end with CRLF");
          return at;
        }
        ++at;
        step_ = Step::kSize;
        break;
      case Step::kTrailer:
        // A trailer line, or the empty line that ends the body. Trailers are read and dropped.
        if (++trailer_bytes_ > kMaxTrailers) {
          fail("the trailers are over " + std::to_string(kMaxTrailers) + " bytes");
          return at;
        }
        if (c == '\r') {
          step_ = Step::kTrailerEnd;
        } else if (c == '\n') {
          fail("a trailer line ends without CR");
          return at;
        } else {
          ++line_bytes_;
        }
        ++at;
        break;
      case Step::kTrailerEnd:
        if (c != '\n') {
          fail("a trailer line's CR is not followed by LF");
          return at;
        }
        ++at;
        if (line_bytes_ == 0) {
          state_ = State::kDone;
          return at;
        }
        line_bytes_ = 0;
        step_ = Step::kTrailer;
        break;
    }
  }
  return at;
}

}  // namespace grasp::api
