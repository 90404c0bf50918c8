#include "chunked_body.h"

#include <algorithm>
#include <cctype>
#include <string_view>

namespace grasp::api {
namespace {

constexpr std::size_t kMaxSizeLine = 1024;  // the size, extensions and CRLF
constexpr std::size_t kMaxTrailers = 8192;
constexpr std::size_t kMaxSizeDigits = 15;  // 2^60: far over any body limit, far from overflow

bool is_tchar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) ||
         std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
}

// The end of a token starting at `at` (at itself when none is there).
std::size_t token_end(std::string_view text, std::size_t at) {
  while (at < text.size() && is_tchar(text[at])) ++at;
  return at;
}

std::size_t skip_blanks(std::string_view text, std::size_t at) {
  while (at < text.size() && (text[at] == ' ' || text[at] == '\t')) ++at;
  return at;
}

// The end of a quoted-string starting at `at` (its opening quote), or npos when it is not one.
std::size_t quoted_end(std::string_view text, std::size_t at) {
  for (++at; at < text.size(); ++at) {
    const auto c = static_cast<unsigned char>(text[at]);
    if (c == '"') return at + 1;
    if (c == '\\') {
      if (++at == text.size()) return std::string_view::npos;
      const auto escaped = static_cast<unsigned char>(text[at]);
      if (escaped < 0x20 && escaped != '\t') return std::string_view::npos;
      if (escaped == 0x7F) return std::string_view::npos;
    } else if ((c < 0x20 && c != '\t') || c == 0x7F) {
      return std::string_view::npos;
    }
  }
  return std::string_view::npos;
}

// Whether what follows a chunk size is chunk extensions as RFC 9112 7.1.1 writes them:
// *( BWS ";" BWS name [ BWS "=" BWS ( token / quoted-string ) ] ), blanks at the end taken as
// the BWS before an extension that never came (a size followed by blanks alone, too).
bool valid_extensions(std::string_view text) {
  std::size_t at = 0;
  while (at < text.size()) {
    at = skip_blanks(text, at);
    if (at == text.size()) return true;
    if (text[at] != ';') return false;
    at = skip_blanks(text, at + 1);
    const std::size_t name = token_end(text, at);
    if (name == at) return false;
    at = skip_blanks(text, name);
    if (at < text.size() && text[at] == '=') {
      at = skip_blanks(text, at + 1);
      if (at < text.size() && text[at] == '"') {
        at = quoted_end(text, at);
        if (at == std::string_view::npos) return false;
      } else {
        const std::size_t value = token_end(text, at);
        if (value == at) return false;
        at = value;
      }
    }
  }
  return true;
}

// Whether a trailer line is a field line: a token, a colon, then a value without control
// characters (but HTAB). A line that starts with whitespace is obsolete folding, refused.
bool valid_trailer(std::string_view line) {
  const std::size_t name = token_end(line, 0);
  if (name == 0 || name == line.size() || line[name] != ':') return false;
  return std::none_of(line.begin() + static_cast<std::ptrdiff_t>(name), line.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return (u < 0x20 && u != '\t') || u == 0x7F;
  });
}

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
          if (!valid_extensions(line_)) {
            fail("a chunk size is followed by something other than extensions (;name=value)");
            return at;
          }
          line_.clear();
          step_ = Step::kSizeEnd;
        } else if (step_ == Step::kExtension) {
          if (c == '\n') {
            fail("a chunk-size line ends without CR");
            return at;
          }
          line_.push_back(c);
        } else if (c == ';' || c == ' ' || c == '\t') {
          if (size_digits_ == 0) {
            fail("a chunk has no size");
            return at;
          }
          line_.push_back(c);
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
          if (line_bytes_ > 0 && !valid_trailer(line_)) {
            fail("a trailer line is not a field (name: value)");
            return at;
          }
          line_.clear();
          step_ = Step::kTrailerEnd;
        } else if (c == '\n') {
          fail("a trailer line ends without CR");
          return at;
        } else {
          ++line_bytes_;
          line_.push_back(c);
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
