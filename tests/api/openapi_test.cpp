// GET /openapi.json describes exactly the routes the server registers: no route undocumented,
// no documented path that answers 404.
#include "openapi.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <utility>

#include "api_server.h"
#include "error.h"
#include "http_server.h"
#include "http_util.h"

namespace grasp {
namespace {

using MethodPath = std::pair<std::string, std::string>;

std::set<MethodPath> registered() {
  std::set<MethodPath> out;
  for (const auto& route : api::registered_routes()) {
    out.insert({route.method, api::path_template(route.pattern)});
  }
  return out;
}

std::set<MethodPath> documented(const nlohmann::json& document) {
  std::set<MethodPath> out;
  for (const auto& [path, operations] : document.at("paths").items()) {
    for (const auto& [method, unused] : operations.items()) {
      std::string upper = method;
      for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      out.insert({upper, path});
    }
  }
  return out;
}

std::string describe(const std::set<MethodPath>& routes) {
  std::string out;
  for (const auto& [method, path] : routes) out += " " + method + " " + path;
  return out.empty() ? " (none)" : out;
}

TEST(OpenApiTest, PathTemplateMapsTheRegexGroups) {
  EXPECT_EQ(api::path_template("/v1/objects/([^/]+)/observations"),
            "/v1/objects/{name}/observations");
  EXPECT_EQ(api::path_template("/v1/annotations/(\\d+)"), "/v1/annotations/{id}");
  EXPECT_EQ(api::path_template("/v2/models/([^/]+)/infer"), "/v2/models/{name}/infer");
  EXPECT_EQ(api::path_template("/v2/models/([^/]+)/versions/(\\d+)/ready"),
            "/v2/models/{name}/versions/{version}/ready");
  EXPECT_EQ(api::path_template("/health"), "/health");
  EXPECT_EQ(api::path_template("/ls/"), "/ls/");
}

TEST(OpenApiTest, DocumentPathsAreExactlyTheRegisteredRoutes) {
  const nlohmann::json document = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  const auto routes = registered();
  const auto paths = documented(document);
  std::set<MethodPath> undocumented;
  std::set<MethodPath> unrouted;
  for (const auto& route : routes) {
    if (!paths.count(route)) undocumented.insert(route);
  }
  for (const auto& path : paths) {
    if (!routes.count(path)) unrouted.insert(path);
  }
  EXPECT_TRUE(undocumented.empty())
      << "registered but not in the document:" << describe(undocumented);
  EXPECT_TRUE(unrouted.empty()) << "in the document but not registered:" << describe(unrouted);
  EXPECT_GE(routes.size(), 30u);
}

TEST(OpenApiTest, EveryOperationDeclaresItsPathParametersAndItsErrorShape) {
  const nlohmann::json document = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  EXPECT_EQ(document["openapi"], "3.0.3");
  const auto& schemas = document["components"]["schemas"];
  ASSERT_TRUE(schemas.contains("Error"));
  EXPECT_EQ(schemas["Error"]["properties"]["error"]["$ref"], "#/components/schemas/ErrorDetail");
  EXPECT_EQ(schemas["ErrorDetail"]["required"], nlohmann::json({"code", "message", "status"}));
  EXPECT_EQ(schemas["OipError"]["properties"]["error"]["type"], "string");
  for (const auto& [path, operations] : document["paths"].items()) {
    for (const auto& [method, op] : operations.items()) {
      SCOPED_TRACE(method + " " + path);
      std::set<std::string> declared;
      for (const auto& p : op.value("parameters", nlohmann::json::array())) {
        if (p["in"] == "path") declared.insert(p["name"].get<std::string>());
      }
      std::set<std::string> in_path;
      for (auto open = path.find('{'); open != std::string::npos; open = path.find('{', open)) {
        const auto close = path.find('}', open);
        in_path.insert(path.substr(open + 1, close - open - 1));
        open = close;
      }
      EXPECT_EQ(declared, in_path);
      const std::string error = path.rfind("/v2", 0) == 0 ? "#/components/responses/OipError"
                                                          : "#/components/responses/Error";
      EXPECT_EQ(op["responses"]["default"]["$ref"], error);
      for (const auto& [status, response] : op["responses"].items()) {
        if (response.contains("$ref")) {
          const std::string name = response["$ref"].get<std::string>().substr(23);
          EXPECT_TRUE(document["components"]["responses"].contains(name)) << name;
        }
      }
    }
  }
}

TEST(OpenApiTest, OperationsHaveUniqueIdsAndTheServerIsNamed) {
  const nlohmann::json document = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  ASSERT_TRUE(document["servers"].is_array());
  EXPECT_EQ(document["servers"][0]["url"], "/");
  std::set<std::string> ids;
  for (const auto& [path, operations] : document["paths"].items()) {
    for (const auto& [method, op] : operations.items()) {
      ASSERT_TRUE(op.contains("operationId")) << method << " " << path;
      EXPECT_TRUE(ids.insert(op["operationId"].get<std::string>()).second)
          << "operationId " << op["operationId"] << " twice";
    }
  }
}

// The security comes from the route table: a write names the key and admits no anonymous
// caller, a read admits one (unless --read-key), a public route needs nothing; only keyed
// operations list 401.
TEST(OpenApiTest, SecurityAnd401FollowTheRouteTable) {
  const nlohmann::json document = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  const nlohmann::json anonymous = nlohmann::json::object();
  for (const auto& route : api::registered_routes()) {
    std::string method = route.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const auto& op = document["paths"][api::path_template(route.pattern)][method];
    SCOPED_TRACE(route.method + " " + route.pattern);
    const auto& security = op["security"];
    if (route.is_public) {
      EXPECT_EQ(security, nlohmann::json::array());
      EXPECT_FALSE(op["responses"].contains("401"));
      continue;
    }
    EXPECT_EQ(security[0], nlohmann::json({{"bearer", nlohmann::json::array()}}));
    const bool admits_anonymous =
        std::find(security.begin(), security.end(), anonymous) != security.end();
    EXPECT_EQ(admits_anonymous, !route.needs_key);
    EXPECT_TRUE(op["responses"].contains("401"));
  }
  const auto& annotate = document["paths"]["/v1/annotations"]["post"];
  EXPECT_EQ(annotate["security"], nlohmann::json::array({{{"bearer", nlohmann::json::array()}}}));
  for (const char* media : {"multipart/form-data", "application/json", "image/*"}) {
    EXPECT_TRUE(annotate["requestBody"]["content"].contains(media)) << media;
  }
}

// A route the server checks the query of documents exactly the parameters it reads, and may be
// 400 for any other; the conditional headers and the ETag are declared where they are used.
TEST(OpenApiTest, QueryParametersAndHeadersFollowTheRouteTable) {
  const nlohmann::json document = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  for (const auto& route : api::registered_routes()) {
    if (!route.checks_query) continue;
    std::string method = route.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const auto& op = document["paths"][api::path_template(route.pattern)][method];
    SCOPED_TRACE(route.method + " " + route.pattern);
    std::string declared;
    for (const auto& p : op.value("parameters", nlohmann::json::array())) {
      if (p["in"] != "query") continue;
      declared += (declared.empty() ? "" : ",") + p["name"].get<std::string>();
    }
    std::string names;
    for (const auto& parameter : api::declared_parameters(route.query)) {
      names += (names.empty() ? "" : ",") + std::string(parameter.name);
    }
    EXPECT_EQ(declared, names);
    EXPECT_TRUE(op["responses"].contains("400"));
  }
  const auto& paths = document["paths"];
  EXPECT_EQ(paths["/v1/annotations"]["get"]["parameters"].size(), 7u);
  // A layout's words are the route table's, as the handler enforces them.
  for (const auto& p : paths["/v1/affordances.csv"]["get"]["parameters"]) {
    if (p["name"] == "layout") {
      EXPECT_EQ(p["schema"],
                nlohmann::json::parse(R"({"type": "string", "enum": ["reference", "tasks"]})"));
    }
  }
  // A page's bounds are the route table's, as the handler enforces them.
  for (const auto& p : paths["/v1/annotations"]["get"]["parameters"]) {
    if (p["name"] == "limit") {
      EXPECT_EQ(p["schema"],
                nlohmann::json::parse(R"({"type": "integer", "minimum": 1, "maximum": 10000})"));
    }
    if (p["name"] == "offset") {
      EXPECT_EQ(p["schema"]["type"], "integer");
      EXPECT_EQ(p["schema"]["minimum"], 0);
    }
  }
  const auto header_names = [](const nlohmann::json& op) {
    std::set<std::string> names;
    for (const auto& p : op.value("parameters", nlohmann::json::array())) {
      if (p["in"] == "header") names.insert(p["name"].get<std::string>());
    }
    return names;
  };
  EXPECT_EQ(header_names(paths["/v1/objects/{name}"]["put"]),
            (std::set<std::string>{"If-Match", "If-None-Match"}));
  EXPECT_EQ(header_names(paths["/v1/annotations/{id}"]["delete"]), std::set<std::string>{});
  // If-None-Match: * only where a write may create: never on a delete, the import or a rebuild.
  EXPECT_EQ(header_names(paths["/v1/objects/{name}"]["delete"]), std::set<std::string>{"If-Match"});
  EXPECT_EQ(header_names(paths["/v1/affordances.csv"]["put"]), std::set<std::string>{"If-Match"});
  EXPECT_EQ(header_names(paths["/v1/objects/{name}/rebuild"]["post"]),
            std::set<std::string>{"If-Match"});
  EXPECT_TRUE(paths["/v1/annotations/{id}"]["delete"]["responses"].contains("412"));
  EXPECT_EQ(header_names(paths["/v1/objects/{name}"]["get"]),
            std::set<std::string>{"If-None-Match"});
  const nlohmann::json etag = {{"$ref", "#/components/headers/ETag"}};
  EXPECT_EQ(paths["/v1/objects/{name}"]["get"]["responses"]["200"]["headers"]["ETag"], etag);
  EXPECT_EQ(paths["/v1/objects/{name}"]["get"]["responses"]["304"]["headers"]["ETag"], etag);
  EXPECT_EQ(paths["/v1/objects"]["get"]["responses"]["200"]["headers"]["ETag"], etag);
  EXPECT_FALSE(
      paths["/v1/objects/{name}"]["delete"]["responses"]["204"]["headers"].contains("ETag"));
  EXPECT_TRUE(
      paths["/v1/objects/{name}"]["put"]["responses"]["201"]["headers"].contains("Location"));
  EXPECT_EQ(paths["/v1/objects/{name}"]["put"]["responses"]["201"]["headers"]["ETag"], etag);
  EXPECT_EQ(paths["/v1/affordances.csv"]["get"]["responses"]["304"]["headers"]["ETag"], etag);
  const auto& error = document["components"]["responses"]["Error"]["headers"];
  EXPECT_TRUE(error.contains("Retry-After"));
  EXPECT_TRUE(error.contains("X-Request-Id"));
}

// How many object schemas with properties `schema` holds, at any depth (through $ref, items,
// properties and oneOf), each expected to refuse other keys.
std::size_t closed_objects(nlohmann::json schema, const nlohmann::json& schemas) {
  if (schema.contains("$ref")) {
    const std::string ref = schema["$ref"];
    schema = schemas[ref.substr(ref.rfind('/') + 1)];
  }
  std::size_t found = 0;
  if (schema.contains("properties")) {
    EXPECT_EQ(schema.value("additionalProperties", nlohmann::json()), false) << schema.dump();
    ++found;
    for (const auto& [name, property] : schema["properties"].items()) {
      found += closed_objects(property, schemas);
    }
  }
  if (schema.contains("items")) found += closed_objects(schema["items"], schemas);
  for (const auto& choice : schema.value("oneOf", nlohmann::json::array())) {
    found += closed_objects(choice, schemas);
  }
  return found;
}

// The server refuses a key it does not read in every form and JSON body of its own (Label
// Studio's and the Open Inference Protocol's bodies are theirs, and take more).
TEST(OpenApiTest, EveryRequestSchemaOfTheServersOwnRefusesUnknownKeys) {
  const nlohmann::json doc = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  const nlohmann::json& schemas = doc["components"]["schemas"];
  std::size_t checked = 0;
  for (const auto& [path, operations] : doc["paths"].items()) {
    if (path.rfind("/v1/", 0) != 0) continue;
    for (const auto& [method, op] : operations.items()) {
      if (!op.contains("requestBody")) continue;
      for (const auto& [type, content] : op["requestBody"]["content"].items()) {
        nlohmann::json schema = content["schema"];
        if (schema.contains("$ref")) {
          const std::string ref = schema["$ref"];
          schema = schemas[ref.substr(ref.rfind('/') + 1)];
        }
        SCOPED_TRACE(method + " " + path + " " + type);
        checked += closed_objects(schema, schemas);
      }
    }
  }
  EXPECT_GE(checked, 19u);  // the bodies, their roi and observations, and the filter a prior reads
}

// Any route answers 415 to a compressed body, and every route but the form readers to a form.
TEST(OpenApiTest, EveryOperationDeclares415AndOipErrorsTheirHeaders) {
  const nlohmann::json doc = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  for (const auto& [path, operations] : doc["paths"].items()) {
    for (const auto& [method, op] : operations.items()) {
      SCOPED_TRACE(method + " " + path);
      EXPECT_TRUE(op["responses"].contains("415"));
    }
  }
  const nlohmann::json& headers = doc["components"]["responses"]["OipError"]["headers"];
  for (const char* name : {"X-Request-Id", "Retry-After", "WWW-Authenticate"}) {
    EXPECT_TRUE(headers.contains(name)) << name;
  }
}

TEST(OpenApiTest, TheStatusesTheServerAnswersAreTheOnesDocumented) {
  const nlohmann::json document = nlohmann::json::parse(api::dump(api::openapi_document("1")));
  const auto& paths = document["paths"];
  EXPECT_TRUE(paths["/v1/objects/{name}"]["put"]["responses"].contains("201"));
  EXPECT_TRUE(paths["/v1/annotations/{id}"]["delete"]["responses"].contains("204"));
  EXPECT_FALSE(paths["/v1/annotations/{id}"]["delete"]["responses"].contains("200"));
  EXPECT_EQ(paths["/v2/health/ready"]["get"]["responses"]["400"]["content"]["application/json"]
                 ["schema"]["$ref"],
            "#/components/schemas/OipReady");
  EXPECT_EQ(paths["/ls/health"]["get"]["responses"]["503"]["content"]["application/json"]["schema"]
                 ["$ref"],
            "#/components/schemas/LsHealth");
  const auto& codes = document["components"]["schemas"]["ErrorDetail"]["properties"]["code"];
  for (ErrorCode code : {ErrorCode::kInvalidInput, ErrorCode::kUnauthorized, ErrorCode::kNotFound,
                         ErrorCode::kConflict, ErrorCode::kPreconditionFailed, ErrorCode::kTooLarge,
                         ErrorCode::kUnsupportedMedia, ErrorCode::kTimeout, ErrorCode::kUnavailable,
                         ErrorCode::kInternal}) {
    const std::string name = error_code_name(code);
    EXPECT_NE(std::find(codes["enum"].begin(), codes["enum"].end(), name), codes["enum"].end())
        << name;
  }
}

TEST(OpenApiTest, ServedAtOpenapiJson) {
  test::ApiServer::Setup setup;
  setup.load_colour_model = false;
  test::ApiServer server(setup);
  auto result = server.client().Get("/openapi.json");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 200);
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/json");
  const auto body = nlohmann::json::parse(result->body);
  EXPECT_EQ(documented(body), registered());
  EXPECT_EQ(body["info"]["title"], "grasp-server");
}

}  // namespace
}  // namespace grasp
