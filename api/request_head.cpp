#include "request_head.h"

#include <algorithm>
#include <cctype>
#include <iterator>

namespace grasp::api {
namespace {

Refusal refuse(std::string message, int status = 400, ErrorCode code = ErrorCode::kInvalidInput) {
  return Refusal{status, code, std::move(message), 0};
}

// RFC 9110's tchar: what a method or a header name may hold.
bool is_token_char(unsigned char c) {
  if (std::isalnum(c)) return true;
  switch (c) {
    case '!':
    case '#':
    case '$':
    case '%':
    case '&':
    case '\'':
    case '*':
    case '+':
    case '-':
    case '.':
    case '^':
    case '_':
    case '`':
    case '|':
    case '~':
      return true;
    default:
      return false;
  }
}

bool is_token(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return is_token_char(static_cast<unsigned char>(c));
  });
}

// A control character other than tab; CR and LF included.
bool is_control(unsigned char c) { return (c < 0x20 && c != '\t') || c == 0x7F; }

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The comma-separated elements of a list-valued header, trimmed, empty ones dropped.
std::vector<std::string_view> list_elements(std::string_view value) {
  std::vector<std::string_view> out;
  std::size_t begin = 0;
  while (begin <= value.size()) {
    std::size_t end = value.find(',', begin);
    if (end == std::string_view::npos) end = value.size();
    const std::string_view element = trim(value.substr(begin, end - begin));
    if (!element.empty()) out.push_back(element);
    begin = end + 1;
  }
  return out;
}

// 1*DIGIT that fits in 64 bits.
std::optional<std::uint64_t> decimal(std::string_view text) {
  if (text.empty()) return std::nullopt;
  // 1*DIGIT (RFC 9110): leading zeros are allowed and do not count toward the 19 digits that
  // cannot overflow.
  while (text.size() > 1 && text.front() == '0') text.remove_prefix(1);
  if (text.size() > 19) return std::nullopt;
  std::uint64_t value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return value;
}

// Reduces an absolute-form target (http://host/path?q) to its origin form (/path?q).
std::optional<std::string> origin_form(std::string_view target) {
  if (!target.empty() && target.front() == '/') return std::string(target);
  for (std::string_view scheme : {"http://", "https://"}) {
    if (target.size() > scheme.size() && same_token(target.substr(0, scheme.size()), scheme)) {
      const std::size_t path = target.find_first_of("/?#", scheme.size());
      if (path == std::string_view::npos || target[path] == '#') return std::string("/");
      std::string out(target.substr(path));
      if (out.front() == '?') out.insert(out.begin(), '/');
      return out;
    }
  }
  return std::nullopt;
}

std::optional<Refusal> parse_request_line(std::string_view line, RequestHead& head) {
  const std::size_t first = line.find(' ');
  const std::size_t second = first == std::string_view::npos ? first : line.find(' ', first + 1);
  if (second == std::string_view::npos || line.find(' ', second + 1) != std::string_view::npos) {
    return refuse("the request line must be METHOD TARGET HTTP/1.1 with one space between");
  }
  head.method = std::string(line.substr(0, first));
  const std::string_view target = line.substr(first + 1, second - first - 1);
  const std::string_view version = line.substr(second + 1);
  if (!is_token(head.method)) return refuse("the request line's method is not a token");
  if (version == "HTTP/1.1") {
    head.minor_version = 1;
  } else if (version == "HTTP/1.0") {
    head.minor_version = 0;
  } else if (version.rfind("HTTP/", 0) == 0) {
    return refuse("only HTTP/1.0 and HTTP/1.1 are served", 505);
  } else {
    return refuse("the request line must end with HTTP/1.1");
  }
  if (target.empty() || std::any_of(target.begin(), target.end(), [](char c) {
        return is_control(static_cast<unsigned char>(c)) || c == '\t';
      })) {
    return refuse("the request target is empty or holds control characters");
  }
  // "OPTIONS *" asks about the server as a whole (RFC 9112 3.2.4): answered before routing.
  auto origin = target == "*" && head.method == "OPTIONS" ? std::string("*") : origin_form(target);
  if (!origin)
    return refuse("the request target must be a path starting with / (or * with OPTIONS)");
  head.target = std::move(*origin);
  // A fragment is the client's own and is never sent (RFC 9110 7.1); one that is goes. A query
  // may hold '?' (RFC 3986 3.4), which the library refuses as a malformed line: a '?' after the
  // first goes on as %3F, which reads back as '?' where the query is decoded.
  if (const std::size_t hash = head.target.find('#'); hash != std::string::npos) {
    head.target.erase(hash);
  }
  if (const std::size_t mark = head.target.find('?'); mark != std::string::npos) {
    for (std::size_t at = head.target.find('?', mark + 1); at != std::string::npos;
         at = head.target.find('?', at + 3)) {
      head.target.replace(at, 1, "%3F");
    }
  }
  // A '%' in the path that begins no %XX is a '%' (as the query reads it): the handlers' library
  // would decode "%u0075" as "u", so "m%u0075g" would name the mug by another spelling.
  for (std::size_t at = head.target.find('%');
       at != std::string::npos && at < head.target.find('?'); at = head.target.find('%', at + 1)) {
    const auto hex = [&](std::size_t i) {
      return i < head.target.size() && std::isxdigit(static_cast<unsigned char>(head.target[i]));
    };
    if (!hex(at + 1) || !hex(at + 2)) head.target.insert(at + 1, "25");
  }
  head.path = head.target.substr(0, head.target.find('?'));
  return std::nullopt;
}

std::optional<Refusal> parse_header_line(std::string_view line, RequestHead& head) {
  if (line.front() == ' ' || line.front() == '\t') {
    return refuse("a header line starts with whitespace (obsolete line folding is not accepted)");
  }
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) return refuse("a header line has no colon");
  const std::string_view name = line.substr(0, colon);
  if (!is_token(name)) {
    return refuse("a header name is not a token (no whitespace before the colon)");
  }
  const std::string_view value = trim(line.substr(colon + 1));
  if (std::any_of(value.begin(), value.end(),
                  [](char c) { return is_control(static_cast<unsigned char>(c)); })) {
    return refuse("the header " + std::string(name) + " holds control characters");
  }
  head.headers.emplace_back(std::string(name), std::string(value));
  return std::nullopt;
}

// Decides the body's framing and the connection's fate from the headers, or refuses.
std::optional<Refusal> frame(RequestHead& head) {
  std::optional<std::uint64_t> length;
  std::vector<std::string> codings;
  std::size_t hosts = 0;
  std::vector<std::string> connection;
  // Fields that take one value (RFC 9110 5.3): sent twice, the library would read the first and
  // a proxy in front perhaps the last, so the two would act on different requests.
  // (If-Match and If-None-Match are lists, which may come on several lines: precondition_of and
  // none_match read them so.)
  static constexpr const char* kSingle[] = {"Authorization", "Content-Type"};
  std::size_t seen[std::size(kSingle)] = {};
  for (const auto& [name, value] : head.headers) {
    for (std::size_t i = 0; i < std::size(kSingle); ++i) {
      if (same_token(name, kSingle[i]) && ++seen[i] > 1) {
        return refuse(std::string("the request has more than one ") + kSingle[i] + " header");
      }
    }
    if (same_token(name, "Content-Length")) {
      const auto elements = list_elements(value);
      if (elements.empty()) return refuse("Content-Length is empty");
      for (std::string_view element : elements) {
        const auto parsed = decimal(element);
        if (!parsed) {
          return refuse("Content-Length must be a decimal number of bytes, not '" +
                        std::string(value) + "'");
        }
        if (length && *length != *parsed) {
          return refuse("the request has two different Content-Length values");
        }
        length = parsed;
      }
    } else if (same_token(name, "Transfer-Encoding")) {
      for (std::string_view element : list_elements(value)) codings.push_back(lower(element));
      if (list_elements(value).empty()) return refuse("Transfer-Encoding is empty");
    } else if (same_token(name, "If-Match")) {
      // The handlers' library drops a header with no value, so "If-Match:" (an unset variable in
      // a script) would write with no condition at all.
      if (list_elements(value).empty()) {
        return refuse("If-Match is empty: send an ETag this server sent (like \"r12\"), or *");
      }
    } else if (same_token(name, "Host")) {
      ++hosts;
    } else if (same_token(name, "Connection")) {
      for (std::string_view element : list_elements(value)) connection.push_back(lower(element));
    } else if (same_token(name, "Expect")) {
      if (!same_token(value, "100-continue")) {
        return refuse("Expect '" + std::string(value) + "' is not supported (only 100-continue)",
                      417);
      }
      head.expect_continue = head.minor_version == 1;
    } else if (same_token(name, "Content-Encoding")) {
      if (!same_token(value, "identity")) {
        return refuse("a request body with Content-Encoding '" + std::string(value) +
                          "' is not accepted: send it uncompressed",
                      415, ErrorCode::kUnsupportedMedia);
      }
    }
  }
  if (head.minor_version == 1 && hosts != 1) {
    return refuse(hosts == 0 ? "an HTTP/1.1 request needs a Host header"
                             : "the request has more than one Host header");
  }
  if (hosts > 1) return refuse("the request has more than one Host header");
  if (!codings.empty()) {
    if (head.minor_version == 0) return refuse("HTTP/1.0 has no Transfer-Encoding");
    if (length) return refuse("the request has both Content-Length and Transfer-Encoding");
    if (codings.size() != 1 || codings[0] != "chunked") {
      return refuse(
          "Transfer-Encoding must be exactly 'chunked' (no other coding is accepted); "
          "or send the body with Content-Length");
    }
    head.framing = BodyFraming::kChunked;
  } else if (length) {
    head.framing = BodyFraming::kLength;
    head.content_length = *length;
  }
  const auto has = [&connection](const char* option) {
    return std::find(connection.begin(), connection.end(), option) != connection.end();
  };
  head.keep_alive = head.minor_version == 1 ? !has("close") : has("keep-alive");
  return std::nullopt;
}

// A method whose body httplib reads whether or not it is announced.
bool reads_a_body(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
}

}  // namespace

bool names_oip_path(std::string_view pending) {
  const std::size_t space = pending.find(' ');
  if (space == std::string_view::npos) return false;
  std::string_view target = pending.substr(space + 1);
  target = target.substr(0, target.find_first_of(" ?#\r\n"));
  return target == "/v2" || target.substr(0, 4) == "/v2/";
}

bool same_token(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::optional<std::string> RequestHead::header(std::string_view name) const {
  for (const auto& [key, value] : headers) {
    if (same_token(key, name)) return value;
  }
  return std::nullopt;
}

std::optional<std::size_t> find_head_end(std::string_view buffer) {
  // A head with bare LF line ends is found too, so that it is refused rather than waited for.
  const std::size_t crlf = buffer.find("\r\n\r\n");
  const std::size_t lf = buffer.find("\n\n");
  if (crlf == std::string_view::npos && lf == std::string_view::npos) return std::nullopt;
  if (lf == std::string_view::npos) return crlf + 4;
  if (crlf == std::string_view::npos) return lf + 2;
  return std::min(crlf + 4, lf + 2);
}

std::variant<RequestHead, Refusal> parse_request_head(std::string_view head,
                                                      const HeadLimits& limits) {
  if (head.size() > limits.max_head) {
    return refuse("the request's headers are over " + std::to_string(limits.max_head) + " bytes",
                  431, ErrorCode::kTooLarge);
  }
  RequestHead out;
  std::size_t at = 0;
  bool first = true;
  while (at < head.size()) {
    const std::size_t end = head.find('\n', at);
    if (end == std::string_view::npos || end == at || head[end - 1] != '\r') {
      return refuse("every line of the request's head must end with CRLF");
    }
    const std::string_view line = head.substr(at, end - 1 - at);
    at = end + 1;
    if (line.find('\r') != std::string_view::npos) {
      return refuse("the request's head holds a CR that does not end a line");
    }
    if (line.empty()) {
      if (first) return refuse("the request has no request line");
      break;  // the blank line that ends the head
    }
    if (first) {
      if (line.size() > limits.max_request_line) {
        return refuse("the request line is over " + std::to_string(limits.max_request_line) +
                          " bytes; send long parameters in a body",
                      414, ErrorCode::kTooLarge);
      }
      if (auto refusal = parse_request_line(line, out)) return *refusal;
      first = false;
      continue;
    }
    if (out.headers.size() == limits.max_headers) {
      return refuse("the request has more than " + std::to_string(limits.max_headers) + " headers",
                    431, ErrorCode::kTooLarge);
    }
    if (line.size() > limits.max_header_line) {
      return refuse("a header line is over " + std::to_string(limits.max_header_line) + " bytes",
                    431, ErrorCode::kTooLarge);
    }
    if (auto refusal = parse_header_line(line, out)) return *refusal;
  }
  if (first) return refuse("the request has no request line");
  if (auto refusal = frame(out)) return *refusal;
  return out;
}

std::string normalized_content_type(std::string_view content_type) {
  constexpr std::string_view kMultipart = "multipart/form-data";
  constexpr std::string_view kForm = "application/x-www-form-urlencoded";
  const std::size_t semicolon = content_type.find(';');
  // The library compares this type case-sensitively; a media type's case means nothing.
  if (same_token(trim(content_type.substr(0, semicolon)), kForm)) {
    return "Application/x-www-form-urlencoded" +
           std::string(semicolon == std::string_view::npos ? "" : content_type.substr(semicolon));
  }
  if (!same_token(trim(content_type.substr(0, semicolon)), kMultipart)) {
    // The handlers compare media types as written in lower case: "Image/JPEG" is image/jpeg.
    std::string out(content_type);
    for (std::size_t i = 0; i < std::min(semicolon, out.size()); ++i) {
      out[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(out[i])));
    }
    return out;
  }
  for (std::size_t at = semicolon; at != std::string_view::npos;) {
    const std::size_t next = content_type.find(';', at + 1);
    const std::string_view parameter =
        trim(content_type.substr(at + 1, next == std::string_view::npos ? next : next - at - 1));
    const std::size_t equals = parameter.find('=');
    if (equals != std::string_view::npos &&
        same_token(trim(parameter.substr(0, equals)), "boundary")) {
      return std::string(kMultipart) +
             "; boundary=" + std::string(trim(parameter.substr(equals + 1)));
    }
    at = next;
  }
  return std::string(content_type);
}

std::string normalized_head(const RequestHead& head, std::size_t body_length) {
  std::string out =
      head.method + " " + head.target + " HTTP/1." + std::to_string(head.minor_version) + "\r\n";
  for (const auto& [name, value] : head.headers) {
    // Range and If-Range go too: the library would answer any number of overlapping ranges,
    // building each part in memory (8 KiB of header asked for 52 MB of the 19 KB index.html), and
    // under 200 at that. RFC 9110 lets a server ignore Range; every answer is whole.
    // Connection is written again below as read (its options are case-insensitive, RFC 9110
    // 7.6.1); the library compares it byte for byte ("Keep-Alive", "close").
    if (same_token(name, "Transfer-Encoding") || same_token(name, "Content-Length") ||
        same_token(name, "Expect") || same_token(name, "Range") || same_token(name, "If-Range") ||
        same_token(name, "Connection")) {
      continue;
    }
    out += name + ": " +
           (same_token(name, "Content-Type") ? normalized_content_type(value) : value) + "\r\n";
  }
  if (!head.keep_alive) {
    out += "Connection: close\r\n";
  } else if (head.minor_version == 0) {
    out += "Connection: Keep-Alive\r\n";
  }
  if (head.framing != BodyFraming::kNone || reads_a_body(head.method)) {
    out += "Content-Length: " + std::to_string(body_length) + "\r\n";
  }
  return out + "\r\n";
}

}  // namespace grasp::api
