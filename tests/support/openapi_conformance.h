#pragma once

// Every response a test receives, checked against GET /openapi.json's own document: the status
// must be one the operation lists (its "default" does not count), the Content-Type one it names,
// and a JSON body must satisfy the schema. ApiServer::client() installs the check on every
// client, so the whole API suite doubles as a conformance test of the document.
//
// The schemas are read by a small validator of the OpenAPI 3.0 subset the document uses
// ($ref, type, nullable, properties, required, additionalProperties, items, enum, minimum,
// maximum); any other keyword is itself a problem, so a richer document cannot pass unread.

#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "openapi.h"

namespace grasp::test {

using Json = api::Json;  // ordered, as the document is built
using Problems = std::vector<std::string>;

namespace detail {

inline const Json& resolve(const Json& document, const Json& node) {
  if (!node.is_object() || !node.contains("$ref")) return node;
  const std::string ref = node["$ref"].get<std::string>();
  static const std::string kPrefix = "#/components/";
  if (ref.rfind(kPrefix, 0) != 0) throw std::runtime_error("unsupported $ref " + ref);
  const std::string rest = ref.substr(kPrefix.size());
  const std::size_t slash = rest.find('/');
  const Json& target =
      document.at("components").at(rest.substr(0, slash)).at(rest.substr(slash + 1));
  return resolve(document, target);
}

inline bool has_type(const Json& value, const std::string& type) {
  if (type == "object") return value.is_object();
  if (type == "array") return value.is_array();
  if (type == "string") return value.is_string();
  if (type == "boolean") return value.is_boolean();
  if (type == "number") return value.is_number();
  if (type == "integer") {
    return value.is_number_integer() ||
           (value.is_number_float() && std::floor(value.get<double>()) == value.get<double>());
  }
  return false;
}

inline void check(const Json& document, const Json& raw_schema, const Json& value,
                  const std::string& where, Problems& problems) {
  static const char* kKnown[] = {
      "$ref",    "type", "nullable", "properties", "required",    "additionalProperties",
      "items",   "enum", "minimum",  "maximum",    "description", "format",
      "example", "oneOf"};
  const Json& schema = resolve(document, raw_schema);
  for (const auto& [keyword, unused] : schema.items()) {
    bool known = false;
    for (const char* k : kKnown) known = known || keyword == k;
    if (!known) problems.push_back(where + ": the validator does not read keyword " + keyword);
  }
  if (value.is_null() && schema.value("nullable", false)) return;
  if (schema.contains("oneOf")) {
    std::size_t fitting = 0;
    Problems first;
    for (const auto& option : schema["oneOf"]) {
      Problems mine;
      check(document, option, value, where, mine);
      if (mine.empty()) ++fitting;
      if (first.empty()) first = mine;
    }
    if (fitting != 1) {
      problems.push_back(where + ": fits " + std::to_string(fitting) +
                         " of the oneOf schemas, not one" +
                         (first.empty() ? "" : " (the first: " + first.front() + ")"));
    }
  }
  if (schema.contains("type") && !has_type(value, schema["type"].get<std::string>())) {
    problems.push_back(where + ": " + value.dump().substr(0, 80) + " is not of type " +
                       schema["type"].get<std::string>());
    return;
  }
  if (schema.contains("enum")) {
    bool listed = false;
    for (const auto& allowed : schema["enum"]) listed = listed || allowed == value;
    if (!listed) problems.push_back(where + ": " + value.dump() + " is not in the enum");
  }
  if (value.is_number()) {
    if (schema.contains("minimum") && value.get<double>() < schema["minimum"].get<double>()) {
      problems.push_back(where + ": " + value.dump() + " is under the minimum");
    }
    if (schema.contains("maximum") && value.get<double>() > schema["maximum"].get<double>()) {
      problems.push_back(where + ": " + value.dump() + " is over the maximum");
    }
  }
  if (value.is_object()) {
    for (const auto& name : schema.value("required", Json::array())) {
      if (!value.contains(name.get<std::string>())) {
        problems.push_back(where + ": lacks the required " + name.get<std::string>());
      }
    }
    const Json properties = schema.value("properties", Json::object());
    for (const auto& [name, item] : value.items()) {
      if (properties.contains(name)) {
        check(document, properties[name], item, where + "." + name, problems);
      } else if (schema.contains("additionalProperties")) {
        const Json& extra = schema["additionalProperties"];
        if (extra.is_boolean() && !extra.get<bool>()) {
          problems.push_back(where + ": has " + name + ", which the schema does not allow");
        } else if (extra.is_object()) {
          check(document, extra, item, where + "." + name, problems);
        }
      }
    }
  }
  if (value.is_array() && schema.contains("items")) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      check(document, schema["items"], value[i], where + "[" + std::to_string(i) + "]", problems);
    }
  }
}

inline std::vector<std::string> segments(const std::string& path) {
  std::vector<std::string> out;
  std::size_t start = 1;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    out.push_back(path.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

// Whether `path` fits `path_template`: {id} and {version} are digits, {name} any one segment.
inline bool fits(const std::string& path_template, const std::string& path) {
  const auto want = segments(path_template);
  const auto got = segments(path);
  if (want.size() != got.size()) return false;
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (want[i] == "{name}" || want[i] == "{task}") {
      if (got[i].empty()) return false;
    } else if (want[i] == "{id}" || want[i] == "{version}") {
      if (got[i].empty() || got[i].find_first_not_of("0123456789") != std::string::npos) {
        return false;
      }
    } else if (want[i] != got[i]) {
      return false;
    }
  }
  return true;
}

inline std::string lower(std::string text) {
  for (auto& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

}  // namespace detail

// The problems of `value` against `schema` (which may be a $ref into `document`).
inline Problems schema_problems(const Json& document, const Json& schema, const Json& value) {
  Problems problems;
  detail::check(document, schema, value, "body", problems);
  return problems;
}

// The problems of one response to `method path` (a query string is ignored). Paths outside the
// document may only be the static page's files (GET, not JSON) or a 404 in the error shape.
// With `headers`, each header the response declares `required` must be among them.
inline Problems response_problems(const Json& document, const std::string& method,
                                  const std::string& path_and_query, int status,
                                  const std::string& content_type, const std::string& body,
                                  const httplib::Headers* headers = nullptr) {
  const std::string path = path_and_query.substr(0, path_and_query.find('?'));
  const std::string verb = detail::lower(method == "HEAD" ? std::string("GET") : method);
  const std::string media = detail::lower(content_type.substr(0, content_type.find(';')));
  const std::string what = method + " " + path + " -> " + std::to_string(status);
  const bool oip = path == "/v2" || path.rfind("/v2/", 0) == 0;
  const Json* operation = nullptr;
  bool path_known = false;
  for (const auto& [path_template, operations] : document.at("paths").items()) {
    if (!detail::fits(path_template, path)) continue;
    path_known = true;
    if (operations.contains(verb)) operation = &operations[verb];
  }
  Json response;
  if (operation) {
    const Json& responses = operation->at("responses");
    const std::string key = std::to_string(status);
    if (!responses.contains(key)) {
      return {what + ": the operation does not document this status"};
    }
    response = detail::resolve(document, responses[key]);
  } else if (status == 404 || (path_known && status == 405)) {
    response = detail::resolve(document, Json{{"$ref", oip ? "#/components/responses/OipError"
                                                           : "#/components/responses/Error"}});
  } else if (!path_known && verb == "get" && (status == 200 || status == 304) &&
             media != "application/json") {
    return {};  // a file of the web page
  } else if (verb == "options" && (status == 204 || status == 200) && body.empty()) {
    return {};  // a CORS preflight
  } else {
    return {what + ": no operation in the document answers this"};
  }
  if (headers != nullptr && response.contains("headers")) {
    for (const auto& [name, declared] : response["headers"].items()) {
      if (detail::resolve(document, declared).value("required", false) && !headers->count(name)) {
        return {what + ": the document says it carries " + name + ", the server sent none"};
      }
    }
  }
  if (method == "HEAD") return {};
  if (!response.contains("content")) {
    if (!body.empty()) return {what + ": the document says no body, the server sent one"};
    return {};
  }
  const Json& content = response["content"];
  if (!content.contains(media)) {
    return {what + ": Content-Type " + content_type + " is not one the document names"};
  }
  if (media != "application/json") return {};
  const Json parsed = Json::parse(body, nullptr, false);
  if (parsed.is_discarded()) return {what + ": the body is not JSON"};
  Problems problems = schema_problems(document, content[media].at("schema"), parsed);
  for (auto& problem : problems) problem = what + ": " + problem;
  return problems;
}

// How many responses the clients' checks have looked at, so a test can see that they run.
inline std::atomic<long>& conformance_checks() {
  static std::atomic<long> count{0};
  return count;
}

inline const Json& served_openapi_document() {
  static const Json document = api::openapi_document("test");
  return document;
}

// Fails the running test for every response `client` receives that `document` (by default the
// one the server serves) does not describe.
inline void check_responses_against_openapi(httplib::Client& client,
                                            const Json& document = served_openapi_document()) {
  client.set_logger(
      [&document](const httplib::Request& request, const httplib::Response& response) {
        conformance_checks()++;
        const Problems problems = response_problems(
            document, request.method, request.path, response.status,
            response.get_header_value("Content-Type"), response.body, &response.headers);
        for (const auto& problem : problems) ADD_FAILURE() << "OpenAPI conformance: " << problem;
      });
}

}  // namespace grasp::test
