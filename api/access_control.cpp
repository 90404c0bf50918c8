#include "access_control.h"

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <random>

#include "base64.h"
#include "error.h"

namespace grasp::api {

bool same_secret(std::string_view given, std::string_view expected) {
  if (expected.empty()) return false;
  unsigned char difference = given.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < given.size(); ++i) {
    difference |= static_cast<unsigned char>(given[i] ^ expected[i % expected.size()]);
  }
  return difference == 0;
}

namespace {

// The credentials after `scheme` and a space; the scheme compares in any case (RFC 9110 11.1:
// "bearer KEY" is "Bearer KEY").
std::optional<std::string> after_scheme(const std::string& authorization, const char* scheme) {
  const std::string_view name(scheme);
  if (authorization.size() <= name.size() || authorization[name.size()] != ' ') return std::nullopt;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) !=
        std::tolower(static_cast<unsigned char>(name[i]))) {
      return std::nullopt;
    }
  }
  return authorization.substr(name.size() + 1);
}

}  // namespace

std::optional<std::string> bearer_key(const std::string& authorization) {
  return after_scheme(authorization, "Bearer");
}

std::optional<std::string> token_key(const std::string& authorization) {
  return after_scheme(authorization, "Token");
}

std::optional<std::string> basic_credentials(const std::string& authorization) {
  const auto encoded = after_scheme(authorization, "Basic");
  if (!encoded) return std::nullopt;
  try {
    return decode_base64(*encoded);
  } catch (const Error&) {
    return std::nullopt;
  }
}

bool is_sane_request_id(std::string_view id) {
  if (id.empty() || id.size() > 128) return false;
  for (unsigned char c : id) {
    if (!std::isalnum(c) && c != '.' && c != '_' && c != ':' && c != '-') return false;
  }
  return true;
}

std::string new_request_id() {
  // A random start per process, so ids from two runs rarely collide in one log.
  static const std::uint64_t start =
      std::random_device{}() ^
      static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  static std::atomic<std::uint64_t> next{0};
  char text[17];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(start * 0x9E3779B97F4A7C15ull + next++));
  return text;
}

std::vector<std::string> parse_cors_origins(const std::vector<std::string>& values) {
  std::vector<std::string> out;
  for (const std::string& value : values) {
    std::size_t begin = 0;
    while (begin <= value.size()) {
      std::size_t end = value.find(',', begin);
      if (end == std::string::npos) end = value.size();
      std::string origin = value.substr(begin, end - begin);
      while (!origin.empty() && std::isspace(static_cast<unsigned char>(origin.back())))
        origin.pop_back();
      while (!origin.empty() && std::isspace(static_cast<unsigned char>(origin.front())))
        origin.erase(0, 1);
      begin = end + 1;
      if (origin.empty()) continue;
      const auto scheme = origin.find("://");
      const bool valid = origin == "*" ||
                         (scheme != std::string::npos && scheme > 0 && origin.size() > scheme + 3 &&
                          origin.find('/', scheme + 3) == std::string::npos);
      if (!valid) {
        throw Error(ErrorCode::kInvalidInput,
                    "--cors-origin wants origins like https://example.org or http://localhost:3000 "
                    "(no path), not '" +
                        origin + "'");
      }
      out.push_back(origin);
    }
  }
  return out;
}

bool origin_allowed(const std::vector<std::string>& allowlist, const std::string& origin) {
  if (origin.empty()) return false;
  for (const std::string& allowed : allowlist) {
    if (allowed == "*" || allowed == origin) return true;
  }
  return false;
}

}  // namespace grasp::api
