// decode_recognize on a request built from the input: the first byte picks the form (multipart
// parts, a JSON body, or a raw body with a query, whose text the server parses itself from the
// request target). The HTTP layer maps grasp::Error and nlohmann's exceptions to 4xx; anything
// else escaping, or a sanitizer report, is a finding.
#include <httplib.h>

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "error.h"
#include "recognize_request.h"

namespace {

// Splits at the first '\x01' (or at the end): returns the head and advances `rest`.
std::string take(std::string_view& rest) {
  const auto at = rest.find('\x01');
  std::string head(rest.substr(0, at));
  rest = at == std::string_view::npos ? std::string_view() : rest.substr(at + 1);
  return head;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  httplib::Request request;
  switch (data[0] % 3) {
    case 0:  // multipart: name \1 content \1 name \1 content ...
      request.set_header("Content-Type", "multipart/form-data; boundary=fuzz");
      while (!rest.empty()) {
        httplib::MultipartFormData part;
        part.name = take(rest);
        part.content = take(rest);
        request.files.emplace(part.name, part);
      }
      break;
    case 1:
      request.set_header("Content-Type", "application/json");
      request.body = std::string(rest);
      break;
    default:  // raw: the query's text as a client wrote it \1 the body
      request.set_header("Content-Type", "image/png");
      request.target = "/v1/recognize?" + take(rest);
      request.body = std::string(rest);
  }
  try {
    const grasp::api::DecodedRecognize decoded = grasp::api::decode_recognize(request);
    if (decoded.requests.empty() || decoded.requests.size() > grasp::api::kMaxBatch)
      __builtin_trap();
  } catch (const grasp::Error&) {
  } catch (const nlohmann::json::exception&) {
  }
  return 0;
}
