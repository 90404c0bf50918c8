#pragma once

#include <string>

#include "json_codec.h"

namespace grasp::api {

// The OpenAPI 3.0 document of the whole HTTP API, served at GET /openapi.json. Its paths and
// methods are exactly those of registered_routes() (tests/api/openapi_test.cpp checks).
Json openapi_document(const std::string& version);

// The document's path template for a route pattern: "([^/]+)" becomes "{name}" and "(\d+)"
// becomes "{id}". The one place where the regex routes meet the templates.
std::string path_template(const std::string& pattern);

}  // namespace grasp::api
