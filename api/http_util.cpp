#include "http_util.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <stdexcept>

#include "error.h"

namespace grasp::api {

namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// application/x-www-form-urlencoded decoding (the WHATWG URL standard's): %XX is the byte XX,
// '+' a space, and anything else, a '%' not followed by two hex digits included, itself. Not
// httplib's decode_url, which also reads the non-standard %uXXXX ("%u006fbject" as "object")
// where a proxy or a filter in front would read other text.
std::string decode_query_text(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '+') {
      out.push_back(' ');
    } else if (c == '%' && i + 2 < text.size() && hex_digit(text[i + 1]) >= 0 &&
               hex_digit(text[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex_digit(text[i + 1]) * 16 + hex_digit(text[i + 2])));
      i += 2;
    } else {
      out.push_back(c);
    }
  }
  return out;
}

// The route's declared query parameters (DeclaredQuery), or nullptr.
thread_local const char* tl_declared_query = nullptr;

// The route's declaration of `key`, checked against how the handler reads it (a list or one
// value); nullopt on a route that declares none (it checks its own fields).
std::optional<DeclaredParameter> check_declared(std::string_view key, bool list) {
  if (tl_declared_query == nullptr) return std::nullopt;
  for (const DeclaredParameter& declared : declared_parameters(tl_declared_query)) {
    if (declared.name != key) continue;
    if (declared.list == list) return declared;
    throw Error(ErrorCode::kInternal,
                "the handler reads the query parameter \"" + std::string(key) + "\" as " +
                    (list ? "a list" : "one value") + ", which its route's table entry does not");
  }
  throw Error(ErrorCode::kInternal, "the handler reads the query parameter \"" + std::string(key) +
                                        "\", which its route's table entry does not list");
}

std::vector<std::string> values_of(const httplib::Request& request, std::string_view key) {
  std::vector<std::string> out;
  for (auto& [name, value] : query_pairs(request)) {
    if (name == key) out.push_back(std::move(value));
  }
  return out;
}

// The query's one value of `key` (declared already), nullopt when absent; given twice, refused.
std::optional<std::string> single_value(const httplib::Request& request, const char* key) {
  std::vector<std::string> values = values_of(request, key);
  if (values.empty()) return std::nullopt;
  if (values.size() > 1) {
    throw Error(ErrorCode::kInvalidInput, "the query gives \"" + std::string(key) + "\" " +
                                              std::to_string(values.size()) +
                                              " times; give it once");
  }
  return std::move(values.front());
}

// Fields that carry an image or a video: a form part or a JSON key, never the query.
constexpr std::string_view kBodyOnlyFields[] = {"image", "images", "video", "frame"};

}  // namespace

void send_json(httplib::Response& response, int status, const Json& body) {
  response.status = status;
  response.set_content(dump(body), "application/json");
}

std::string etag(std::int64_t revision) { return "\"r" + std::to_string(revision) + "\""; }

Precondition precondition_of(const httplib::Request& request) {
  Precondition out;
  for (const char* name : {"If-Match", "If-None-Match"}) {
    if (request.get_header_value_count(name) > 1) {
      throw Error(ErrorCode::kInvalidInput,
                  std::string(name) + " on a write takes one ETag (or *), on one line");
    }
  }
  // If-Match is evaluated first (RFC 9110 13.2.2), so one that is given must not be skipped for
  // If-None-Match; a write states one condition.
  if (request.has_header("If-None-Match") && request.has_header("If-Match")) {
    throw Error(ErrorCode::kInvalidInput, "a write takes If-Match or If-None-Match, not both");
  }
  if (request.has_header("If-None-Match")) {
    if (request.get_header_value("If-None-Match") != "*") {
      throw Error(ErrorCode::kInvalidInput, "If-None-Match supports only \"*\" on writes");
    }
    out.kind = Precondition::Kind::kAbsent;
    return out;
  }
  if (!request.has_header("If-Match")) return out;
  std::string tag = request.get_header_value("If-Match");
  if (tag == "*") {
    out.kind = Precondition::Kind::kExists;
    return out;
  }
  // RFC 9110 compares If-Match strongly: a weak tag never matches, so the write is not made.
  const bool weak = tag.rfind("W/", 0) == 0;
  if (weak) tag.erase(0, 2);
  if (tag.size() >= 2 && tag.front() == '"' && tag.back() == '"')
    tag = tag.substr(1, tag.size() - 2);
  // Only the tag as the server writes it: "r" and the revision's digits, without a sign, a space
  // or a leading zero (strtoll would read "r+2" and "r02" as r2, which no strong comparison does).
  const std::string digits = tag.size() > 1 && tag[0] == 'r' ? tag.substr(1) : "";
  const bool canonical =
      digits.size() <= 18 && digits_value(digits) && (digits == "0" || digits[0] != '0');
  if (!canonical) {
    throw Error(ErrorCode::kInvalidInput,
                "If-Match must be an ETag this server sent (like \"r12\") or *");
  }
  const std::int64_t revision = std::stoll(digits);
  if (weak) {
    throw Error(ErrorCode::kPreconditionFailed,
                "If-Match compares ETags strongly, so W/\"r" + std::to_string(revision) +
                    "\" never matches; send the ETag as the server sent it, \"r" +
                    std::to_string(revision) + "\"");
  }
  out.kind = Precondition::Kind::kRevision;
  out.revision = revision;
  return out;
}

void refuse_unknown_field(const std::string& key, const std::vector<std::string_view>& known) {
  if (std::find(known.begin(), known.end(), key) != known.end()) return;
  std::string names;
  for (std::string_view name : known) {
    names += std::string(names.empty() ? "" : ", ") + std::string(name);
  }
  throw Error(ErrorCode::kInvalidInput, "unknown field \"" + key + "\" (known: " + names + ")");
}

void refuse_unknown_fields(const httplib::Request& request,
                           const std::vector<std::string_view>& known, const nlohmann::json* body) {
  for (const auto& [key, unused] : query_pairs(request)) {
    if (std::find(std::begin(kBodyOnlyFields), std::end(kBodyOnlyFields), key) !=
        std::end(kBodyOnlyFields)) {
      throw Error(ErrorCode::kInvalidInput, "\"" + key +
                                                "\" is sent in the body (a form part, a JSON key "
                                                "or the body itself), not in the query");
    }
    refuse_unknown_field(key, known);
  }
  for (const auto& [key, unused] : request.files) refuse_unknown_field(key, known);
  if (body != nullptr && body->is_object()) {
    for (const auto& [key, unused] : body->items()) refuse_unknown_field(key, known);
  }
}

bool none_match(const httplib::Request& request, std::int64_t revision) {
  const std::size_t lines = request.get_header_value_count("If-None-Match");
  if (lines == 0) return false;
  // A list may come on several lines; they read as one, joined by commas (RFC 9110 5.3).
  std::string header;
  for (std::size_t i = 0; i < lines; ++i) {
    header += (i == 0 ? "" : ",") + request.get_header_value("If-None-Match", i);
  }
  const std::string tag = etag(revision);
  std::size_t at = 0;
  while (at <= header.size()) {
    std::size_t end = header.find(',', at);
    if (end == std::string::npos) end = header.size();
    std::string item = header.substr(at, end - at);
    const auto space = [](char c) { return c == ' ' || c == '\t'; };
    while (!item.empty() && space(item.front())) item.erase(0, 1);
    while (!item.empty() && space(item.back())) item.pop_back();
    if (item.rfind("W/", 0) == 0) item.erase(0, 2);
    if (item == "*" || item == tag) return true;
    at = end + 1;
  }
  return false;
}

std::string encode_path_segment(const std::string& text) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : text) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out.push_back(static_cast<char>(c));
    } else {
      out += {'%', kHex[c >> 4], kHex[c & 15]};
    }
  }
  return out;
}

std::string query_or(const httplib::Request& request, const char* key,
                     const std::string& fallback) {
  return query_param(request, key).value_or(fallback);
}

std::vector<std::pair<std::string, std::string>> query_pairs(const httplib::Request& request) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::size_t mark = request.target.find('?');
  if (mark == std::string::npos) return out;
  const std::string_view query = std::string_view(request.target).substr(mark + 1);
  std::size_t at = 0;
  while (at <= query.size()) {
    std::size_t end = query.find('&', at);
    if (end == std::string_view::npos) end = query.size();
    const std::string_view pair = query.substr(at, end - at);
    at = end + 1;
    if (pair.empty()) continue;  // "a=1&&b=2", a trailing '&'
    const std::size_t equals = pair.find('=');
    std::string key = decode_query_text(pair.substr(0, equals));
    if (key.empty()) {
      throw Error(ErrorCode::kInvalidInput,
                  "the query has a pair without a name (\"" + std::string(pair) + "\")");
    }
    std::string value = equals == std::string_view::npos
                            ? std::string()
                            : decode_query_text(pair.substr(equals + 1));
    out.emplace_back(std::move(key), std::move(value));
  }
  return out;
}

std::vector<std::string_view> split_names(std::string_view list) {
  std::vector<std::string_view> out;
  while (!list.empty()) {
    const std::size_t comma = std::min(list.find(','), list.size());
    if (comma > 0) out.push_back(list.substr(0, comma));
    list.remove_prefix(std::min(comma + 1, list.size()));
  }
  return out;
}

DeclaredQuery::DeclaredQuery(const char* names) : previous_(tl_declared_query) {
  tl_declared_query = names;
}

DeclaredQuery::~DeclaredQuery() { tl_declared_query = previous_; }

std::optional<std::uint64_t> digits_value(std::string_view text) {
  const bool digits =
      !text.empty() && text.size() <= 19 &&
      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits) return std::nullopt;
  std::uint64_t value = 0;
  for (char c : text) value = value * 10 + static_cast<std::uint64_t>(c - '0');
  return value;
}

std::vector<DeclaredParameter> declared_parameters(std::string_view declared) {
  std::vector<DeclaredParameter> out;
  for (std::string_view entry : split_names(declared)) {
    DeclaredParameter parameter;
    const std::size_t equals = entry.find('=');
    parameter.name = entry.substr(0, equals);
    if (equals != std::string_view::npos && entry.find("..") == std::string_view::npos) {
      std::string_view words = entry.substr(equals + 1);
      while (true) {
        const std::size_t bar = std::min(words.find('|'), words.size());
        if (bar == 0) {
          throw std::logic_error("the query declaration \"" + std::string(entry) +
                                 "\" has an empty choice");
        }
        parameter.choices.push_back(words.substr(0, bar));
        if (bar == words.size()) break;
        words.remove_prefix(bar + 1);
      }
    } else if (equals != std::string_view::npos) {
      const std::string_view range = entry.substr(equals + 1);
      const std::size_t dots = range.find("..");
      const auto least = digits_value(range.substr(0, dots));
      const auto most =
          dots == std::string_view::npos ? std::nullopt : digits_value(range.substr(dots + 2));
      if (!least || !most || *least > *most) {
        throw std::logic_error("the query declaration \"" + std::string(entry) +
                               "\" is not name=least..most");
      }
      parameter.whole_number = true;
      parameter.least = *least;
      parameter.most = *most;
    } else if (entry.size() > 2 && entry.substr(entry.size() - 2) == "[]") {
      parameter.name = entry.substr(0, entry.size() - 2);
      parameter.list = true;
    }
    out.push_back(parameter);
  }
  return out;
}

std::vector<std::string> query_values(const httplib::Request& request, std::string_view key) {
  check_declared(key, true);
  return values_of(request, key);
}

std::optional<std::string> query_param(const httplib::Request& request, const char* key) {
  check_declared(key, false);
  return single_value(request, key);
}

std::optional<std::uint64_t> query_count(const httplib::Request& request, const char* key) {
  const auto declared = check_declared(key, false);
  if (!declared || !declared->whole_number) {
    throw Error(ErrorCode::kInternal, "the handler reads the query parameter \"" +
                                          std::string(key) +
                                          "\" as a number, which its route's table entry does "
                                          "not declare with bounds");
  }
  const auto given = single_value(request, key);
  if (!given) return std::nullopt;
  // Digits only: strtoull would also take leading spaces and a sign ("+5", " 5", "-0").
  const auto value = digits_value(*given);
  if (!value || *value < declared->least || *value > declared->most) {
    throw Error(ErrorCode::kInvalidInput, std::string(key) + " must be a whole number from " +
                                              std::to_string(declared->least) + " to " +
                                              std::to_string(declared->most));
  }
  return value;
}

std::string query_choice(const httplib::Request& request, const char* key) {
  const auto declared = check_declared(key, false);
  if (!declared || declared->choices.empty()) {
    throw Error(ErrorCode::kInternal, "the handler reads the query parameter \"" +
                                          std::string(key) +
                                          "\" as one of some words, which its route's table "
                                          "entry does not declare");
  }
  const auto given = single_value(request, key);
  if (!given) return std::string(declared->choices.front());
  const auto& choices = declared->choices;
  if (std::find(choices.begin(), choices.end(), *given) != choices.end()) return *given;
  std::string words;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    words += (i == 0                    ? ""
              : i + 1 == choices.size() ? " or "
                                        : ", ") +
             ("\"" + std::string(choices[i]) + "\"");
  }
  throw Error(ErrorCode::kInvalidInput,
              std::string(key) + " must be " + words + ", not '" + *given + "'");
}

std::string content_type_phrase(const httplib::Request& request) {
  std::string type = request.get_header_value("Content-Type");
  const std::size_t end = std::min(type.find(';'), type.size());
  for (std::size_t i = 0; i < end; ++i) {
    type[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(type[i])));
  }
  const bool form = type.rfind("application/x-www-form-urlencoded", 0) == 0;
  return "Content-Type '" + type + "'" + (form ? " (curl -d's default)" : "");
}

std::optional<std::string> form_field(const httplib::Request& request, const char* key) {
  if (request.is_multipart_form_data()) {
    const std::size_t n = request.files.count(key);
    if (n > 1) {
      throw Error(ErrorCode::kInvalidInput, "the form has " + std::to_string(n) + " \"" +
                                                std::string(key) + "\" parts; send it once");
    }
    if (n == 1) return request.files.find(key)->second.content;
  }
  return query_param(request, key);
}

}  // namespace grasp::api
