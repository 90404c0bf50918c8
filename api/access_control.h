#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grasp::api {

// Compares in time that depends only on the lengths, so a key cannot be guessed byte by byte.
// False whenever the lengths differ or `expected` is empty.
bool same_secret(std::string_view given, std::string_view expected);

// The KEY of "Authorization: Bearer KEY"; nullopt for any other form.
std::optional<std::string> bearer_key(const std::string& authorization);
// The KEY of "Authorization: Token KEY", the scheme Label Studio sends; nullopt otherwise.
std::optional<std::string> token_key(const std::string& authorization);
// "user:password" from "Authorization: Basic BASE64"; nullopt for any other form or bad base64.
std::optional<std::string> basic_credentials(const std::string& authorization);

// A client's X-Request-Id we echo: 1 to 128 characters of [A-Za-z0-9._:-].
bool is_sane_request_id(std::string_view id);
// A fresh id: 16 hex digits, unique within the process.
std::string new_request_id();

// --cors-origin values, each one origin or a comma-separated list; invalid_input for an entry
// that is not scheme://host[:port] (or "*").
std::vector<std::string> parse_cors_origins(const std::vector<std::string>& values);
bool origin_allowed(const std::vector<std::string>& allowlist, const std::string& origin);

}  // namespace grasp::api
