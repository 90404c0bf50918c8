#pragma once

#include <string>
#include <string_view>

namespace grasp::api {

// Decodes standard or URL-safe base64, ignoring whitespace and an optional "data:...;base64,"
// prefix. invalid_input on any other character or a bad length.
std::string decode_base64(std::string_view text);

// URL-safe base64 with padding, as Python's base64.urlsafe_b64encode writes it.
std::string encode_base64url(std::string_view bytes);

}  // namespace grasp::api
